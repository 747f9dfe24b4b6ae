"""``--spec NAME=VALUE``: the design, the simulation, the real-time run and the reproduction
use the user's specifications; bad ones are one line on stderr with exit 2."""

import re

import pytest

from maglevkit.cli import main
from maglevkit.control.design import Specs
from maglevkit.experiments import paper, reproduction
from maglevkit.plant import Rig


def _gain(out: str, controller: str, name: str) -> float:
    """The value of gain ``name`` in the ``[controller]`` block of ``maglev design``'s output."""
    block = out.split(f"[{controller}]")[1].split("\n[")[0]
    return float(re.search(rf"^  {name} = (\S+)", block, re.M).group(1))


def test_no_spec_and_default_specs_print_the_same_report(capsys):
    assert main(["design"]) == 0
    plain = capsys.readouterr().out
    assert main(["design", "--spec", "pd_settling_time=0.16"]) == 0
    assert capsys.readouterr().out == plain
    assert "kp = 94.9103 A/m" in plain and "specification" not in plain


def test_a_spec_changes_the_design_as_the_closed_form_says(capsys):
    argv = ["design", "--spec", "pd_settling_time=0.3", "--spec", "omega_n=6"]
    assert main([*argv, "--spec", "tdc_fd_error_poles=-30,-30"]) == 0
    out = capsys.readouterr().out
    assert "specification pd_settling_time = 0.3 (default 0.16)" in out
    assert "specification tdc_fd_error_poles = (-30.0, -30.0) (default (-20.0, -20.0))" in out
    assert _gain(out, "pd", "kp") < 94.9103  # slower settling, less gain
    assert _gain(out, "mpd", "omega_n") == 6.0
    # TDC-FD: k1 = a_m1 - p1 p2 with a_m1 = wn^2; k2 = a_m2 + p1 + p2 with a_m2 = 2 zeta wn.
    assert _gain(out, "tdc-fd", "k1") == pytest.approx(36.0 - 900.0)
    assert _gain(out, "tdc-fd", "k2") == pytest.approx(2 * 0.89 * 6.0 - 60.0, rel=1e-5)


def test_design_reads_a_rig_file(capsys, tmp_path):
    rig = Rig.paper().with_(sample_time=2e-3).to_toml(tmp_path / "rig.toml")
    assert main(["design", "--rig", str(rig)]) == 0
    assert "Ts = 0.002 s" in capsys.readouterr().out


@pytest.mark.parametrize("command", ["design", "simulate", "run", "reproduce"])
@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ("omega=6", ("specification name must be one of", "pd_settling_time", "'omega'")),
        ("omega_n=fast", ("omega_n must be a number",)),
        ("tdc_fd_error_poles=-30", ("tdc_fd_error_poles must be two poles",)),
        ("omega_n", ("--spec must be NAME=VALUE",)),
    ],
)
def test_bad_specs_are_one_line_and_exit_2(capsys, tmp_path, command, spec, words):
    extra = {
        "simulate": ["--controller", "pd", "--setpoint", "1", "--out", str(tmp_path)],
        "run": ["--controller", "pd", "--setpoint", "1"],
        "reproduce": ["--quick", "--out", str(tmp_path)],
    }.get(command, [])
    assert main([command, *extra, "--spec", spec]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    assert not any(tmp_path.iterdir())


class _Designed(Exception):
    """Raised by a spy once it has seen what a command designs or plans with."""


def test_run_designs_with_the_specs(monkeypatch):
    seen = []

    def spy(rig, specs=None):
        seen.append(specs)
        raise _Designed

    monkeypatch.setattr(paper, "controllers", spy)
    with pytest.raises(_Designed):
        main(["run", "--controller", "pd", "--setpoint", "1", "--spec", "omega_n=6"])
    assert seen == [Specs(omega_n=6.0)]


def test_reproduce_plans_with_the_specs(monkeypatch, tmp_path):
    seen = []

    def spy(rig, plan, progress, ready=None):
        seen.append(plan)
        raise _Designed

    monkeypatch.setattr(reproduction, "reproduce", spy)
    with pytest.raises(_Designed):
        main(["reproduce", "--quick", "--out", str(tmp_path), "--spec", "omega_n=6"])
    (plan,) = seen
    assert plan.specs == Specs(omega_n=6.0)
    rows = plan.to_rows()
    assert rows[-1] == ("design specification omega_n", "6.0")
    assert rows[:-1] == paper.Plan.quick().to_rows()  # no spec rows by default


def test_simulate_runs_the_spec_design_on_the_nonlinear_rig(monkeypatch, capsys, tmp_path):
    real, seen = paper.controllers, []

    def spy(rig, specs=None):
        seen.append(specs)
        return real(rig, specs)

    monkeypatch.setattr(paper, "controllers", spy)
    argv = ["simulate", "--controller", "pd", "--setpoint", "1", "--duration", "2.5"]
    assert main([*argv, "--spec", "pd_settling_time=0.12", "--out", str(tmp_path)]) == 0
    assert seen == [Specs(pd_settling_time=0.12)]
    row = next(line for line in capsys.readouterr().out.splitlines() if "| simulate" in line)
    cells = [c.strip() for c in row.split("|")]
    assert cells[4] == "levitating" and float(cells[5]) < 0.12  # default PD: 0.135 s
