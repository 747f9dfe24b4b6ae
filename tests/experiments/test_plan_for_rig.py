"""The paper's experiments mapped to another rig (``Plan.for_rig`` for ``maglev reproduce``,
``Battery.for_rig`` for ``maglev compare``, both by one ``RigMap``): on the two example rigs
the set-points, sweep, spike, load and impulse land in the rig's own range about its own
operating point, and the sweep then finds the controllers holding it there."""

import json
from pathlib import Path

import numpy as np
import pytest

from maglevkit.cli import main
from maglevkit.experiments import catalog, paper
from maglevkit.experiments.compare import Battery
from maglevkit.plant import Rig

RIGS = Path(__file__).resolve().parents[2] / "examples" / "rigs"


def test_the_papers_rig_maps_to_the_papers_plan_and_battery():
    for plan in (paper.Plan(), paper.Plan.quick()):
        assert plan.for_rig(Rig.paper()) is plan
    for battery, default in ((Battery(), Battery()), (Battery.quick(), Battery.quick())):
        assert battery.for_rig(Rig.paper()) == default
    # the paper's own rig file too (its values as the file has them)
    assert Battery().for_rig(catalog.load_rig(None)) == Battery()


# The scale by hand from the rig files: the paper's rig has 1 mm below its 1 mm design
# point and 4 mm above it (stops at 0 and 5 mm). Quanser: 8 mm below 8 mm, 5 mm above
# (stop 13 mm), s = min(8/1, 5/4) = 1.25. MagnetoShield: 3.5 mm below 3.5 mm, 1.5 mm above
# (stop 5 mm), s = min(3.5/1, 1.5/4) = 0.375.
@pytest.mark.parametrize(("name", "s", "sweep_points"), [
    ("quanser-maglev", 1.25, 26),  # 2.5 mm at the paper's 0.1 mm step
    ("magnetoshield", 0.375, 21),  # the paper's 21 points, 0.0375 mm apart
])
def test_the_plan_lands_in_the_rigs_range(name, s, sweep_points):
    rig = Rig.from_toml(RIGS / f"{name}.toml")
    base = paper.Plan()
    plan = base.for_rig(rig)
    z0 = rig.design_z0
    assert plan.anchor == z0
    np.testing.assert_allclose(plan.step_setpoints, z0 + s * (np.array(base.step_setpoints)
                                                              - 1e-3), atol=1e-9)
    sweep = np.array(plan.sweep_setpoints)
    np.testing.assert_allclose(sweep[[0, -1]], [z0 - 0.4e-3 * s, z0 + 1.6e-3 * s], atol=1e-9)
    assert sweep.size == sweep_points and np.min(np.abs(sweep - z0)) < 1e-9
    assert np.max(np.diff(sweep)) <= 0.1e-3 + 1e-12
    assert plan.event_setpoint == pytest.approx(z0 + 0.5e-3 * s, abs=1e-9)
    # Every set-point between the stops and inside the sensor's calibrated span.
    every = np.concatenate([plan.step_setpoints, sweep, [plan.event_setpoint]])
    lo = max(rig.stops.z_min, getattr(rig.sensor.calibration, "z_min", rig.stops.z_min))
    assert np.all((every >= lo) & (every < rig.stops.z_max))
    assert plan.spike == pytest.approx(3e-3 * s)
    assert plan.hold.band == pytest.approx(0.1e-3 * s)
    assert plan.added_mass / rig.mass == pytest.approx(2.2e-3 / 7.34e-3)
    assert plan.force_impulse / rig.mass == pytest.approx(-0.5e-3 / 7.34e-3 * s)
    assert (plan.step_duration, plan.event_time) == (base.step_duration, base.event_time)
    # The paper's own sweep (0.6-2.6 mm) misses the design point of either rig.
    assert not np.any(np.isclose(base.sweep_setpoints, z0))


@pytest.mark.parametrize("name", ["quanser-maglev", "magnetoshield"])
def test_the_mapped_sweep_finds_the_operating_point_held(name):
    """PD holds its own design point, and TDC on the observer's velocity rate every point
    of the mapped sweep (with the paper's sweep, PD fell at every set-point of both)."""
    rig = Rig.from_toml(RIGS / f"{name}.toml")
    plan = paper.Plan.quick().for_rig(rig)
    pd = paper.sweep(rig, "pd", plan)
    assert pd.anchor == rig.design_z0
    assert pd.held[np.argmin(np.abs(pd.setpoints - rig.design_z0))]
    assert pd.range.low <= rig.design_z0 <= pd.range.high
    assert np.all(paper.sweep(rig, "tdc-obs-rate", plan).held)


@pytest.mark.parametrize(("name", "s"), [("quanser-maglev", 1.25), ("magnetoshield", 0.375)])
def test_compares_battery_is_mapped_as_the_plan_is(name, s):
    """The same map as ``maglev reproduce``'s: the same sweep, spike, load, impulse and
    bands; and the step set-points, region-of-attraction starts and velocities by hand."""
    rig = Rig.from_toml(RIGS / f"{name}.toml")
    plan, b = paper.Plan().for_rig(rig), Battery().for_rig(rig)
    z0, paper_b = rig.design_z0, Battery()
    assert b.sweep == plan.sweep_setpoints
    assert (b.spike, b.added_mass, b.impulse, b.hold) == (
        plan.spike, plan.added_mass, plan.force_impulse, plan.hold)
    assert b.setpoint == plan.event_setpoint
    np.testing.assert_allclose(b.steps, z0 + s * (np.array(paper_b.steps) - 1e-3), atol=1e-9)
    np.testing.assert_allclose(b.roa_positions, z0 + s * (np.array(paper_b.roa_positions) - 1e-3),
                               atol=1e-9)
    np.testing.assert_allclose(b.roa_velocities, s * np.array(paper_b.roa_velocities))
    np.testing.assert_allclose(np.array(b.mass_sweep) / rig.mass,
                               np.array(paper_b.mass_sweep) / 7.34e-3)
    every = np.concatenate([b.sweep, b.steps, b.map_setpoints, b.roa_positions])
    assert np.all((every >= rig.stops.z_min) & (every <= rig.stops.z_max))
    assert (b.step_duration, b.event_time, b.map_mass_errors, b.map_delays) == (
        paper_b.step_duration, paper_b.event_time, paper_b.map_mass_errors, paper_b.map_delays)
    # the quick battery's coarser sweep keeps the design point on its grid
    quick = np.array(Battery.quick().for_rig(rig).sweep)
    assert np.min(np.abs(quick - z0)) < 1e-9 and np.max(np.diff(quick)) <= 0.2e-3 + 1e-12


def test_maglev_compare_follows_the_rig(capsys, tmp_path):
    """``maglev compare --rig`` on the MagnetoShield: the range is swept about its 3.5 mm
    and both controllers hold the design point (with the paper's 0.6-2.6 mm sweep PD held
    none of it and the range was anchored off the sweep)."""
    rig_file = RIGS / "magnetoshield.toml"
    out = tmp_path / "compare"
    assert main(["compare", "--rig", str(rig_file), "--quick", "--controllers",
                 "pd,tdc-obs-rate", "--json", "--out", str(out)]) == 0
    result = json.loads(capsys.readouterr().out)
    z0 = Rig.from_toml(rig_file).design_z0
    assert result["ranges"]["pd"]["range_mm"].startswith(f"{z0 * 1e3:g} mm")
    assert result["rows"]["tdc-obs-rate"]["range_mm"] >= 0.5  # most of the 3.35-4.1 mm sweep
    assert all(result["rows"][n]["settling_s"] is not None for n in ("pd", "tdc-obs-rate"))
    assert "3.6875 mm" in result["maps"]["pd"]["settling"]["title"]  # the events' set-point
