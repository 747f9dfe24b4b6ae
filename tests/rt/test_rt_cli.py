"""``maglev run`` as a user runs it: bad input is one line on stderr with exit 2 and nothing
run; a run prints its timing and writes its log; a safety stop exits 3 with its reason;
SIGINT and SIGTERM sent to a real ``maglev run`` process give 130 and 143, 0 A and a log."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from maglevkit import exits
from maglevkit.cli import main
from maglevkit.rt import RunLog

#: Timing is not what these tests check: a loaded machine must not turn them into overruns.
CALM = ["--max-late", "1000"]


class NotADriver:
    """Has ``read`` but neither ``write`` nor ``close``."""

    def read(self):
        return 0.0


class BrokenDriver:
    """A driver whose constructor fails, as when its board is not plugged in."""

    def __init__(self, rig):
        raise OSError("no board on /dev/ttyACM0")

    def read(self):
        return 0.0

    def write(self, volts):
        pass

    def close(self):
        pass


def _fails(capsys, argv, *words):
    try:
        status = main(argv)
    except SystemExit as exc:
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, err


BASE = ["run", "--controller", "pd", "--setpoint", "1"]


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["run", "--controller", "lqr", "--setpoint", "1"], ("--controller", "lqr")),
        (["run", "--controller", "pd", "--setpoint", "x"], ("--setpoint", "number")),
        (["run", "--controller", "pd", "--setpoint", "7"], ("--setpoint",)),
        ([*BASE, "--duration", "0.2"], ("--duration", "control start")),
        ([*BASE, "--duration", "-1"], ("--duration",)),
        ([*BASE, "--max-late", "0"], ("--max-late",)),
        ([*BASE, "--window", "3"], ("--window", "LO:HI")),
        ([*BASE, "--window", "3:1"], ("--window", "LO < HI")),
        ([*BASE, "--driver", "serial"], ("--driver", "module:Class")),
        ([*BASE, "--driver", "no_such_module_xyz:Driver"], ("--driver", "cannot import")),
        ([*BASE, "--driver", f"{__name__}:NotADriver"], ("--driver", "not a driver class")),
        ([*BASE, "--driver", f"{__name__}:Missing"], ("--driver", "not a driver class")),
        ([*BASE, "--driver", f"{__name__}:BrokenDriver"], ("--driver", "no board")),
        ([*BASE, "--driver", "fault:boom@1"], ("fault must be one of",)),
        ([*BASE, "--rig", "/no/such/rig.toml"], ("no such rig file",)),
        ([*BASE, "--rig", "/"], ("is a directory",)),
        ([*BASE, "--out", "/"], ("--out", "is a directory")),
        ([*BASE, "--out", __file__ + "/log.csv"], ("--out", "is a file")),
        ([*BASE, "--duration", "1e9"], ("memory budget of 512 MB", "--memory-budget")),
        ([*BASE, "--memory-budget", "-5"], ("--memory-budget",)),
        ([*BASE, "--stop-time", "0"], ("--stop-time",)),
        ([*BASE, "--frozen-time", "nan"], ("--frozen-time",)),
        ([*BASE, "--window", "-9:-8"], ("window", "holds none")),
    ],
)
def test_bad_input(capsys, argv, words):
    _fails(capsys, argv, *words)


def test_a_short_run_on_the_simulated_rig(capsys, tmp_path, ideal_rig):
    rig_file = tmp_path / "ideal.toml"
    ideal_rig.to_toml(rig_file)
    out = tmp_path / "run.csv"
    argv = [*BASE, "--duration", "0.6", "--rig", str(rig_file), "--out", str(out), *CALM,
            "--window", "-1:5"]  # negative numbers as typed
    assert main(argv) == 0
    text = capsys.readouterr().out
    for words in ("missed deadlines", "lateness: median", "final reading", "wrote",
                  "stop: completed"):
        assert words in text, text
    log = RunLog.load(out)
    # every deadline executed or counted missed; a late wake-up may skip the last ones
    assert log.time.size + log.missed == 601
    assert 0.6 - log.worst_lateness - 1e-9 <= log.time[-1] <= 0.6 + 1e-9
    assert log.stop_reason == "completed" and log.command[-1] > 0.1


def test_a_module_that_fails_to_import(capsys, tmp_path, monkeypatch):
    (tmp_path / "badboard.py").write_text("raise RuntimeError('board library missing')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    _fails(capsys, [*BASE, "--driver", "badboard:Board"], "cannot import", "board library")


def _safety_stop(capsys, tmp_path, argv, reason):
    """Run ``maglev run argv --out CSV``: it must exit 3, name ``reason`` and keep a log that
    ends with that reason and 0 A. Returns (captured output, the log)."""
    out = tmp_path / "run.csv"
    assert main([*argv, "--out", str(out), *CALM]) == exits.SAFETY_STOP
    captured = capsys.readouterr()
    assert f"stop: {reason}" in captured.err
    log = RunLog.load(out)
    assert log.stop_reason == reason and log.command[-1] == 0.0
    return captured, log


def test_a_safety_stop_exits_3_and_keeps_the_log(capsys, tmp_path):
    argv = [*BASE, "--duration", "2", "--driver", "fault:nan@0.8"]
    captured, log = _safety_stop(capsys, tmp_path, argv, "bad_reading")
    assert "stop: bad_reading: the reading was NaN" in captured.err
    assert "wrote" in captured.out
    assert math.isnan(log.raw[-1]) and math.isnan(log.reading[-1])  # logged as NaN
    assert log.time[-1] == pytest.approx(0.8, abs=0.05)


def test_the_papers_tdc_stops_at_the_face(capsys, tmp_path):
    """The first failure of the issue: TDC at 1.5 mm ends with the magnet on the coil."""
    argv = ["run", "--controller", "tdc", "--setpoint", "1.5", "--duration", "4"]
    captured, log = _safety_stop(capsys, tmp_path, argv, "at_face")
    assert "final true position (simulated rig): 5.0000" in captured.out
    assert log.time[-1] < 4.0


def test_a_magnetoshield_sensor_pinned_at_the_grounds_reading_trips_at_support(capsys, tmp_path):
    """The MagnetoShield's sensor pinned at its lowest output reads as the magnet on its
    support while the magnet flies to the face; the PD then holds only 0.08 mA above the
    lift-off current, and noise dips it below that: the up/down count still trips."""
    rig = Path(__file__).parents[2] / "examples" / "rigs" / "magnetoshield.toml"
    argv = ["run", "--rig", str(rig), "--controller", "pd", "--setpoint", "3.5",
            "--duration", "4", "--driver", "fault:sensor-low@1.5"]
    captured, log = _safety_stop(capsys, tmp_path, argv, "at_support")
    assert "final true position (simulated rig): 5.0000" in captured.out
    # at least the 1.5 s of stop_time after the fault, and before the run's end
    assert 1.5 + 1.5 <= log.time[-1] < 4.0


def test_help_lists_the_exit_statuses(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for words in ("0 completed", "2 a user's mistake", "3 a safety stop", "130 SIGINT",
                  "143 SIGTERM"):
        assert words in text, text


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "status", "reason"), [
    (signal.SIGINT, 130, "interrupted"),
    (signal.SIGTERM, 143, "terminated"),
])
def test_a_signal_to_a_running_maglev_run(tmp_path, signum, status, reason):
    """The contract of every stop, through a recording driver: at most one read after the
    signal, 0 A as the last write with no read after it, one close, one log row per read."""
    out, record = tmp_path / "run.csv", tmp_path / "record.json"
    cmd = [sys.executable, "-m", "maglevkit", *BASE, "--setpoint", "1.5", "--duration", "60",
           "--out", str(out), "--driver", "recording_driver:Recording", *CALM]
    env = {**os.environ, "MAGLEV_TEST_RECORD": str(record),
           "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent),
                                          os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=tmp_path)
    started = proc.stderr.readline()  # printed just before the loop starts
    if "compiling the numerical kernels once" in started:  # an empty Numba cache says so first
        started = proc.stderr.readline()
    assert "Ctrl-C or SIGTERM stops it at 0 A" in started, started
    time.sleep(1.5)
    proc.send_signal(signum)
    sent = time.perf_counter()  # after the signal: a parent descheduled here cannot fail it
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == status, stderr
    assert f"stop: {reason}" in stderr and "Traceback" not in stderr
    log = RunLog.load(out)
    assert log.stop_reason == reason
    assert log.command[-1] > 0.1  # levitating when the signal came, then 0 A
    assert log.time[-1] > 1.0
    calls = json.loads(record.read_text())
    assert sum(t > sent for t in calls["read_times"]) <= 1
    assert calls["last_write"] == 0.0 and calls["last_write_read"] == calls["reads"]
    assert calls["closes"] == 1
    assert log.time.size == calls["reads"]
    assert {p.name for p in tmp_path.iterdir()} == {"run.csv", "record.json"}  # no temporary
    assert "final reading" in stdout
    assert np.all(np.isfinite(log.command))
