"""``maglev design --controller NAME --out FILE.toml`` and ``--controller-file`` on
``simulate``, ``run``, ``reproduce`` and ``export``; bad files are one line, exit 2."""

import shutil

import numpy as np
import pytest

from maglevkit import rt
from maglevkit.cli import main
from maglevkit.experiments import paper, reproduction
from maglevkit.plant import Rig
from maglevkit.rt import RunLog
from maglevkit.sim import Trajectory


def _status(argv):
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def _data(folder):
    """The trajectory CSV simulate wrote into ``folder`` (not the plot's data)."""
    return [p for p in folder.glob("*.csv") if not p.name.endswith("-plot.csv")]


class _Planned(Exception):
    pass


def _fails(capsys, argv, *words):
    assert _status(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, err


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """The designed PD of an ideal rig, saved by maglev design, and a copy with kp x 1.3."""
    d = tmp_path_factory.mktemp("files")
    Rig.ideal().to_toml(d / "ideal.toml")
    path = d / "pd.toml"
    assert main(["design", "--rig", str(d / "ideal.toml"), "--controller", "pd",
                 "--out", str(path)]) == 0
    text = path.read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("kp = "))
    kp = float(line.split("=")[1].split("#")[0])
    edited = d / "stiff.toml"
    edited.write_text(text.replace(line, f"kp = {1.3 * kp!r}"))
    return {"dir": d, "pd": path, "stiff": edited, "kp": kp}


def test_design_saves_one_controller(saved, capsys):
    text = saved["pd"].read_text()
    assert 'law = "pd"' in text and "kD = " in text and "[rig.amplifier]" in text
    assert main(["design", "--controller", "tdc-fd"]) == 0
    out = capsys.readouterr().out
    assert "[tdc-fd]" in out and "[pd]" not in out  # only the one asked for


def test_simulate_runs_the_file_and_an_edit_takes_effect(saved, tmp_path, capsys):
    runs = {}
    for key in ("pd", "stiff"):
        argv = ["simulate", "--controller-file", str(saved[key]), "--setpoint", "1.5",
                "--duration", "1.5", "--out", str(tmp_path / key)]
        assert main(argv) == 0
        assert "levitating" in capsys.readouterr().out
        (csv,) = _data(tmp_path / key)
        runs[key] = Trajectory.load(csv)
    # Same file as the designed PD on the same rig: the same run.
    assert main(["simulate", "--controller", "pd", "--rig", str(saved["dir"] / "ideal.toml"),
                 "--setpoint", "1.5", "--duration", "1.5", "--out", str(tmp_path / "d")]) == 0
    (csv,) = _data(tmp_path / "d")
    designed = Trajectory.load(csv)
    np.testing.assert_array_equal(runs["pd"].z, designed.z)
    assert np.max(np.abs(runs["stiff"].z - runs["pd"].z)) > 1e-6  # the edited kp acts


def test_run_and_export_take_the_file(saved, tmp_path, capsys, monkeypatch):
    ran = []

    def spy(controller, *args, **kwargs):
        ran.append(controller.parameters()["kp"])
        return loop(controller, *args, **kwargs)

    loop = rt.run
    monkeypatch.setattr(rt, "run", spy)
    for key in ("pd", "stiff"):
        log = tmp_path / f"{key}.csv"
        status = main(["run", "--controller-file", str(saved[key]), "--setpoint", "1",
                       "--duration", "0.8", "--out", str(log)])
        assert status in (0, 3) and RunLog.load(log).time.size > 0  # 3: overrun when busy
    assert ran == [saved["kp"], 1.3 * saved["kp"]]  # the loop ran the edited gain
    if shutil.which("cc") is None:
        return
    assert main(["export", "--controller-file", str(saved["stiff"]), "--out",
                 str(tmp_path / "c")]) == 0
    text = (tmp_path / "c" / "maglev_controller.c").read_text()
    assert repr(1.3 * saved["kp"]) in text  # the edited gain is the exported constant


def test_reproduce_runs_the_file_in_place_of_the_designed_one(saved, monkeypatch):
    seen = []

    def spy(rig, plan, progress, ready=None):
        seen.append((rig, plan))
        raise _Planned

    monkeypatch.setattr(reproduction, "reproduce", spy)
    with pytest.raises(_Planned):
        main(["reproduce", "--quick", "--controller-file", str(saved["stiff"])])
    ((rig, plan),) = seen
    assert rig == Rig.ideal()  # the file's rig
    (fixed,) = plan.fixed
    assert fixed.parameters()["kp"] == 1.3 * saved["kp"]
    used = paper.controllers(rig, plan.specs, plan.fixed)["pd"]
    assert used.parameters()["kp"] == 1.3 * saved["kp"]
    assert paper.controllers(rig, plan.specs)["pd"].parameters()["kp"] == saved["kp"]


def test_bad_files_and_options_are_one_line(saved, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(saved["pd"].read_text().replace("kD = ", "kd = "))
    sim = ["simulate", "--setpoint", "1"]
    _fails(capsys, [*sim, "--controller-file", str(bad)], "bad.toml", "params.kd is not a key")
    _fails(capsys, [*sim, "--controller-file", str(tmp_path / "none.toml")], "no such")
    _fails(capsys, [*sim, "--controller-file", str(saved["pd"]), "--controller", "pd"],
           "not both")
    _fails(capsys, sim, "--controller or --controller-file is required")
    _fails(capsys, [*sim, "--controller-file", str(saved["pd"]), "--spec", "omega_n=6"],
           "--spec designs a controller")
    _fails(capsys, [*sim, "--controller-file", str(saved["pd"]), "--z0", "1.5"],
           "designed on another rig")
    _fails(capsys, ["design", "--out", str(tmp_path / "x.toml")], "give --controller NAME")
    _fails(capsys, ["design", "--controller", "lqr"], "--controller must be one of")
    _fails(capsys, ["reproduce", "--controller-file", str(saved["pd"]), "--controller-file",
                    str(saved["stiff"])], "two files hold a 'pd' controller")
