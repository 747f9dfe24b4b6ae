"""The gain schedule's default span follows the rig's design point (``Specs.gs_span``): the
paper's 0.5-2.5 mm about its 1 mm, mapped as ``maglev reproduce --rig`` maps its plan; a
span given with ``--spec`` is used as it is."""

from pathlib import Path

import numpy as np
import pytest

from maglevkit.cli import main
from maglevkit.control.design import Specs
from maglevkit.control.gain_scheduled import table
from maglevkit.csvfile import read_csv
from maglevkit.errors import MaglevError
from maglevkit.experiments.paper import full_design
from maglevkit.plant import Rig

RIGS = Path(__file__).resolve().parents[2] / "examples" / "rigs"


def _gs(rig, specs=None):
    return full_design(rig, specs).loops["gain-scheduled"].controller


def test_the_papers_rig_keeps_its_span_and_gains():
    rig = Rig.paper()
    gs = _gs(rig)
    t = table(gs.values)
    assert (t["z"][0], t["z"][-1]) == (0.5e-3, 2.5e-3)
    # the same gains as the span given explicitly, and each node the PD pair at the rig's
    # linearization there
    explicit = _gs(rig, Specs(gs_z_lo=0.5e-3, gs_z_hi=2.5e-3))
    assert gs.values.keys() == explicit.values.keys()
    for key, value in gs.values.items():
        np.testing.assert_array_equal(value, explicit.values[key])
    wc = float(gs.values["omega_c"][0])
    for zk, kp in zip(t["z"], t["kp"], strict=True):
        lin = rig.linearize(zk)
        assert kp == pytest.approx((lin.a + wc**2) / lin.b, rel=1e-6)


# s by hand from the rig files (tests/experiments/test_plan_for_rig.py): Quanser 1.25 about
# 8 mm, MagnetoShield 0.375 about 3.5 mm.
@pytest.mark.parametrize(("name", "lo", "hi"), [
    ("quanser-maglev", 8e-3 - 0.5e-3 * 1.25, 8e-3 + 1.5e-3 * 1.25),
    ("magnetoshield", 3.5e-3 - 0.5e-3 * 0.375, 3.5e-3 + 1.5e-3 * 0.375),
])
def test_the_default_span_is_mapped_to_the_rig(name, lo, hi):
    rig = Rig.from_toml(RIGS / f"{name}.toml")
    assert Specs().gs_span(rig, rig.design_z0) == pytest.approx((lo, hi), abs=1e-12)
    t = table(_gs(rig).values)
    np.testing.assert_allclose(t["z"][[0, -1]], [lo, hi], atol=1e-12)
    for zk, i0 in zip(t["z"], t["i0"], strict=True):
        assert i0 == pytest.approx(float(rig.equilibrium_current(zk)), rel=1e-9)


def test_a_given_span_wins_and_z0_moves_the_default():
    rig = Rig.from_toml(RIGS / "quanser-maglev.toml")
    assert Specs(gs_z_lo=6.5e-3, gs_z_hi=11.5e-3).gs_span(rig, 8e-3) == (6.5e-3, 11.5e-3)
    # one end given, the other mapped: 8 + 1.25 * 1.5 mm
    assert Specs(gs_z_lo=7e-3).gs_span(rig, 8e-3) == pytest.approx((7e-3, 9.875e-3))
    # --z0 9 mm: 9 mm below and 4 mm above, s = min(9/1, 4/4) = 1
    assert Specs().gs_span(rig, 9e-3) == pytest.approx((8.5e-3, 10.5e-3))
    for crossed in (Specs(gs_z_lo=10e-3), Specs(gs_z_lo=2e-3, gs_z_hi=1e-3)):
        with pytest.raises(MaglevError, match="gs_z_hi must be > gs_z_lo"):
            crossed.gs_span(rig, 8e-3)


@pytest.mark.parametrize("name", ["quanser-maglev", "magnetoshield"])
def test_gain_scheduling_holds_each_rig_from_rest(capsys, tmp_path, name):
    """With the paper's absolute span Quanser's magnet hit the solenoid and the MagnetoShield's
    sat 1.3 mm off its set-point (the table clipped far from z0)."""
    path = RIGS / f"{name}.toml"
    z0 = Rig.from_toml(path).design_z0
    assert main(["simulate", "--rig", str(path), "--controller", "gain-scheduled",
                 "--setpoint", f"{z0 * 1e3:g}", "--duration", "3", "--out", str(tmp_path)]) == 0
    assert "outcome: levitating" in capsys.readouterr().out
    (csv,) = [p for p in tmp_path.glob("*.csv") if not p.name.endswith("-plot.csv")]
    cols = read_csv(csv).columns
    last = cols["t"] >= cols["t"][-1] - 1.0
    assert abs(cols["z"][-1] - z0) < 0.1e-3 and np.ptp(cols["z"][last]) < 0.1e-3
