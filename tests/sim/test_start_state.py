"""A scenario's start state: free flight from it before the control starts (closed form),
the default start on the support, and starts outside the stops refused."""

import numpy as np
import pytest

from maglevkit.errors import MaglevError
from maglevkit.sim import Scenario, simulate


def test_the_magnet_flies_ballistically_from_its_start_until_the_control_starts(
        ideal_rig, make_pd):
    z0, v0 = np.array([3e-3, 2e-3, 4e-3]), np.array([0.1, 0.0, -0.05])
    scenario = Scenario(duration=1.0, start_position=z0, start_velocity=v0)
    traj = simulate(ideal_rig, make_pd(ideal_rig), scenario)
    g = ideal_rig.gravity
    t = traj.time
    flight = t <= 0.02  # all three are still in the air (the first lands at 20.2 ms)
    assert np.all(traj.i[:, flight] == 0.0)  # no current before the control start
    expected = z0[:, None] + v0[:, None] * t[flight] - 0.5 * g * t[flight] ** 2
    np.testing.assert_allclose(traj.z[:, flight], expected, rtol=0, atol=1e-12)
    before = t < ideal_rig.control_start
    assert np.all(traj.z[:, before][:, -1] == ideal_rig.stops.z_min)  # landed by then


def test_the_default_start_is_at_rest_on_the_support(paper_rig, make_pd):
    pd = make_pd(paper_rig)
    a = simulate(paper_rig, pd, Scenario(duration=1.0, setpoint=1e-3))
    b = simulate(paper_rig, pd, Scenario(duration=1.0, setpoint=1e-3,
                                         start_position=paper_rig.stops.z_min))
    for name, values in a.channels.items():
        assert np.array_equal(values, b.channels[name]), name


def test_a_start_outside_the_stops_is_refused(ideal_rig, make_pd):
    outside = Scenario(duration=1.0, start_position=[1e-3, 9e-3])
    for _ in range(2):  # every time: a refused scenario is not kept
        with pytest.raises(MaglevError, match=r"^start_position must lie within the stops"):
            simulate(ideal_rig, make_pd(ideal_rig), outside)


def test_start_fields_are_batch_fields():
    assert Scenario(start_position=[1e-3, 2e-3]).batch_size == 2
    assert Scenario(start_velocity=[0.0, 0.1, 0.2]).batch_size == 3
    with pytest.raises(MaglevError, match="must have 1 or 3 values to match the batch"):
        Scenario(start_position=[1e-3, 2e-3], start_velocity=[0.0, 0.1, 0.2])
    with pytest.raises(MaglevError, match="^start_velocity"):
        Scenario(start_velocity=float("nan"))
