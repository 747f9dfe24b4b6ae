"""The engine against independent references: python-control's discrete loop, single runs,
a halved RK4 step; and its outcomes and argument checks."""

import control
import numpy as np
import pytest

from maglevkit.control import ModelFollowingPD
from maglevkit.errors import MaglevError
from maglevkit.sim import OutcomeRules, Save, Scenario, simulate


def reference_loop(rig, controller, setpoint, duration):
    """The same closed loop from python-control's ZOH model of the linear plant.

    The plant is ``rig.linearize(z0)`` (eq. 6) as a python-control system, sampled by
    ``control.sample_system``; the controller runs through its Python path
    (``Controller.update``), one sample at a time, from the control start, with
    ``rig.delay_samples`` samples of delay. Before the first command acts, the magnet rests
    on the support (the tests check it is pushed down there).
    """
    z0 = rig.force.linear_z0
    lin = rig.linearize(z0)
    ts = rig.sample_time
    cont = control.ss([[0.0, 1.0], [lin.a, 0.0]], [[0.0], [lin.b]], [[1.0, 0.0]], [[0.0]])
    plant = control.sample_system(cont, ts, method="zoh")
    A, B, C = (np.asarray(M) for M in (plant.A, plant.B, plant.C))
    n_t = int(round(duration / ts)) + 1
    k_start = int(round(rig.control_start / ts))
    ctrl = controller.copy()
    ctrl.reset(1, 0.0)
    x = np.array([-z0, 0.0])  # on the support, at rest
    pending = [0.0] * rig.delay_samples
    z = np.zeros(n_t)
    for k in range(k_start, n_t):
        z[k] = z0 + (C @ x)[0]
        pending.append(ctrl.update(z[k], setpoint)[0])
        applied = pending.pop(0)
        if k - rig.delay_samples < k_start:
            assert rig.derivs(0.0, 0.0, applied, applied)[1] < 0  # still held by the support
            continue
        x = A @ x + B[:, 0] * (applied - lin.i0)
    return z


@pytest.mark.parametrize("delay", [0, 1])
def test_linear_plant_matches_python_control_discrete_loop(linear_rig, delay, make_pd):
    rig = linear_rig.with_(delay_samples=delay)
    pd = make_pd(rig)
    traj = simulate(rig, pd, Scenario(duration=2.0, setpoint=1.2e-3))
    want = reference_loop(rig, pd, 1.2e-3, 2.0)
    k_start = int(round(rig.control_start / rig.sample_time))
    got = traj.z[0]
    assert got[k_start + 1 + delay :].min() > 0  # lifted off and never back on a stop
    err = np.abs(got[k_start:] - want[k_start:]).max() / np.abs(want).max()
    assert err < 1e-6
    assert traj.outcome[0] == "levitating"


def test_batch_equals_single_runs_bitwise(paper_rig, make_pd):
    """Noise, quantization, per-run set-points, masses, seeds and gains. The chunks of 17
    runs fill the integrator's vector lanes (4 runs per AVX2 instruction) and leave runs to
    its scalar remainder; a single run is all remainder."""
    n = 17
    kp = make_pd(paper_rig).params[0, 1] * np.linspace(0.9, 1.2, n)
    pd = make_pd(paper_rig, kp=kp)
    setpoints = np.linspace(0.8e-3, 1.6e-3, n)
    masses = np.linspace(2.2e-3, 0.0, n)
    events = {"spikes": [(1.0, 3e-3)], "mass_steps": [(1.2, 1e-3)], "force_steps": [(1.3, 1e-3)]}
    batch = simulate(
        paper_rig,
        pd,
        Scenario(duration=1.5, setpoint=setpoints, added_mass=masses, seed=np.arange(n), **events),
    )
    for k in range(n):
        one = simulate(
            paper_rig,
            make_pd(paper_rig, kp=kp[k]),
            Scenario(duration=1.5, setpoint=setpoints[k], added_mass=masses[k], seed=k, **events),
        )
        for name, arr in one.channels.items():
            assert np.array_equal(arr[0], batch.channels[name][k]), name
        assert one.outcome[0] == batch.outcome[k]
        for name, values in one.metrics.as_dict().items():  # each run's sums on their own
            assert values[0] == getattr(batch.metrics, name)[k], name


def test_batch_in_several_chunks_equals_one_chunk(paper_rig, monkeypatch, make_pd):
    from maglevkit.sim import engine

    pd = make_pd(paper_rig)
    scenario = Scenario(duration=0.8, setpoint=np.linspace(0.8e-3, 1.8e-3, 5), seed=[3, 1, 4, 1, 5])
    whole = simulate(paper_rig, pd, scenario)
    monkeypatch.setattr(engine, "CHUNK_BYTES", 1)  # one run per chunk, across threads
    parts = simulate(paper_rig, pd, scenario)
    assert np.array_equal(whole.z, parts.z) and np.array_equal(whole.outcome, parts.outcome)


def test_reference_model_channels_and_batch(paper_rig, make_pd):
    mpd = make_pd(paper_rig, cls=ModelFollowingPD)
    setpoints = np.array([1.0e-3, 1.4e-3])
    batch = simulate(paper_rig, mpd, Scenario(duration=3.0, setpoint=setpoints, seed=[0, 1]))
    assert batch.xm.shape == batch.z.shape and batch.vm.shape == batch.z.shape
    assert np.allclose(batch.xm[:, -1], setpoints, rtol=1e-3)
    one = simulate(paper_rig, mpd, Scenario(duration=3.0, setpoint=setpoints[1], seed=1))
    assert np.array_equal(one.xm[0], batch.xm[1]) and np.array_equal(one.z[0], batch.z[1])


#: Halving the RK4 step (4 -> 8 substeps per 1 ms sample) changes the position by less
#: than this, m, with the paper's rig (voltage amplifier, Hall sensor) unquantized.
HALVING_TOL_Z = 1e-6
#: ... and the coil current by less than this, A.
HALVING_TOL_I = 1e-3


def test_halving_the_step_changes_the_trajectory_little(smooth_rig, make_pd):
    pd = make_pd(smooth_rig)
    scenario = Scenario(
        duration=2.0, setpoint=1e-3, ramps=[(1.0, 1.5, 1.5e-3)], force_impulses=[(1.7, 1e-4)]
    )
    coarse, fine = (simulate(smooth_rig, pd, scenario, substeps=s) for s in (4, 8))
    assert np.abs(coarse.z - fine.z).max() < HALVING_TOL_Z
    assert np.abs(coarse.i - fine.i).max() < HALVING_TOL_I
    assert coarse.outcome[0] == fine.outcome[0] == "levitating"


def test_fourth_order_convergence_on_a_smooth_trajectory(ideal_rig, make_pd):
    """A current source: lift-off falls on a sample, so the trajectory is smooth per step."""
    pd = make_pd(ideal_rig)
    scenario = Scenario(duration=1.5, setpoint=1e-3)
    z = {s: simulate(ideal_rig, pd, scenario, substeps=s).z for s in (1, 2, 4)}
    e1, e2 = np.abs(z[1] - z[4]).max(), np.abs(z[2] - z[4]).max()
    assert e1 / e2 > 10  # ~ (2^4 - 1) / (1 - 2^-4) ... the error falls by ~16 per halving


def test_zero_command_never_lifts_and_falls(ideal_rig, make_pd):
    pd = make_pd(ideal_rig, i0=0.0, kp=1e-9, kD=0.0)
    traj = simulate(ideal_rig, pd, Scenario(duration=1.0))
    assert traj.outcome[0] == "fell"
    assert np.all(traj.z == ideal_rig.stops.z_min)


def test_huge_current_hits_the_solenoid(ideal_rig, make_pd):
    pd = make_pd(ideal_rig, i0=5.0, u_max=10.0)
    traj = simulate(ideal_rig, pd, Scenario(duration=1.0))
    assert traj.outcome[0] == "hit_solenoid"
    assert traj.z.max() == ideal_rig.stops.z_max


def test_runaway_current_diverges_with_finite_values(ideal_rig, make_pd):
    pd = make_pd(ideal_rig, i0=1e300, u_max=np.inf)
    traj = simulate(ideal_rig, pd, Scenario(duration=1.0), rules=OutcomeRules(max_current=1e3))
    assert traj.outcome[0] == "diverged"
    assert traj.end_time[0] < 1.0
    for arr in traj.channels.values():
        assert np.all(np.isfinite(arr))


def test_relay_like_command_is_saturated(ideal_rig, make_pd):
    """A very stiff PD between tight limits bangs between them while it still levitates."""
    pd = make_pd(ideal_rig, kp=3e4, kD=20.0, u_min=0.25, u_max=0.36)
    traj = simulate(ideal_rig, pd, Scenario(duration=3.0))
    assert traj.outcome[0] == "saturated"
    assert traj.z[0, -1000:].min() > 0


def test_lost_magnet_after_lift_off_fell(ideal_rig, make_pd):
    pd = make_pd(ideal_rig, u_max=0.4)
    traj = simulate(ideal_rig, pd, Scenario(duration=2.0, force_steps=[(1.0, -0.05)]))
    assert traj.outcome[0] == "fell"
    assert traj.z[0, 600:1000].min() > 0  # it was levitating before the force


def test_disturbances_act_where_they_should(ideal_rig, make_pd):
    pd = make_pd(ideal_rig)
    base = simulate(ideal_rig, pd, Scenario(duration=1.5))
    spiked = simulate(ideal_rig, pd, Scenario(duration=1.5, spikes=[(1.0, 3e-3)]))
    kicked = simulate(ideal_rig, pd, Scenario(duration=1.5, force_impulses=[(1.0, 1e-4)]))
    j = 1000
    assert np.array_equal(base.z[:, : j + 1], spiked.z[:, : j + 1])
    assert spiked.y[0, j] - base.y[0, j] == pytest.approx(3e-3, rel=1e-9)
    assert np.array_equal(base.z[:, : j + 1], kicked.z[:, : j + 1])
    # one interval of J/Ts gives a velocity kick of J/m (the rest of the dynamics is small)
    dv = kicked.v[0, j + 1] - base.v[0, j + 1]
    assert dv == pytest.approx(1e-4 / ideal_rig.mass, rel=0.02)


def test_simulate_leaves_the_controller_alone(ideal_rig, make_pd):
    pd = make_pd(ideal_rig)
    before = pd.state
    simulate(ideal_rig, pd, Scenario(duration=1.0))
    assert np.array_equal(pd.state, before)


def test_rig_args_are_the_rigs_vectors_read_once_per_rig(paper_rig):
    from maglevkit.plant.kernels import measure_many
    from maglevkit.sim.engine import _RIGS_KEPT, rig_args

    nominal = paper_rig.with_(**{"coil.resistance": 2.9})
    args = rig_args(paper_rig, nominal)
    assert rig_args(paper_rig, nominal) is args  # kept
    assert rig_args(paper_rig) is not args  # another pair
    for kept, fresh in [
        (args.plant.sp, paper_rig.sensor_params(nominal)),
        (args.plant.ap, paper_rig.actuator_params(nominal)),
        (args.plant.pp, paper_rig.plant_params()),
    ]:
        np.testing.assert_array_equal(kept, fresh)
    assert not np.array_equal(args.plant.ap, rig_args(paper_rig).plant.ap)  # nominal volts/A
    z = np.array([paper_rig.stops.z_min])
    np.testing.assert_array_equal(
        args.rest_reading, measure_many(paper_rig.sensor_params(nominal), z, 0 * z, 0 * z, 0 * z))
    assert (args.ts, args.control_start, args.k_start) == (1e-3, 0.5, 500)
    assert (args.plant.z_lo, args.plant.z_hi) == (paper_rig.stops.z_min, paper_rig.stops.z_max)
    assert args.q_limits == paper_rig.output_range
    # A changed rig is another object: read afresh; only the last few pairs are kept.
    others = [paper_rig.with_(**{"sensor.noise_std": 1e-4 * (k + 1)}) for k in range(_RIGS_KEPT)]
    assert [rig_args(r).noise_std for r in others] == [1e-4 * (k + 1) for k in range(_RIGS_KEPT)]
    assert rig_args(paper_rig, nominal) is not args


def test_a_repeated_run_is_the_same_run_and_its_trajectory_is_its_own(paper_rig, make_pd):
    pd = make_pd(paper_rig)
    scenario = Scenario(duration=1.0, setpoint=1.2e-3, steps=[(0.8, 1e-3)])
    first = simulate(paper_rig, pd, scenario)
    first.time[:] = -1.0  # the caller's arrays: nothing kept is changed
    first.z[:] = -1.0
    again = simulate(paper_rig, pd, scenario)
    fresh = simulate(paper_rig, pd, Scenario(duration=1.0, setpoint=1.2e-3, steps=[(0.8, 1e-3)]))
    np.testing.assert_array_equal(again.time, np.arange(1001) * paper_rig.sample_time)
    for name, values in fresh.channels.items():
        np.testing.assert_array_equal(again.channels[name], values, err_msg=name)
    assert again.metrics.as_dict() == fresh.metrics.as_dict()


def test_a_run_starts_from_the_reset_state_whatever_the_controllers_own(paper_rig, make_pd):
    pd = make_pd(paper_rig)
    scenario = Scenario(duration=1.0, start_position=[0.0, 1e-3])
    first = simulate(paper_rig, pd, scenario)
    pd.reset(2, 2e-3)  # the controller's own state moves; a run starts from reset's
    pd.update([1.5e-3, 1.7e-3], 1e-3)
    again = simulate(paper_rig, pd, scenario)
    afresh = simulate(paper_rig, make_pd(paper_rig), scenario)
    assert afresh.z[1, 0] == 1e-3 and first.z[1, 0] == 1e-3
    for name, values in afresh.channels.items():
        np.testing.assert_array_equal(first.channels[name], values, err_msg=name)
        np.testing.assert_array_equal(again.channels[name], values, err_msg=name)


def test_a_bad_nominal_rig_is_refused_every_time(paper_rig, make_pd):
    other = paper_rig.with_(sample_time=2e-3)
    for _ in range(2):
        with pytest.raises(MaglevError, match="sample_time must equal"):
            simulate(paper_rig, make_pd(paper_rig), Scenario(duration=1.0), nominal=other)


def test_save_keeps_channels_and_decimates(ideal_rig, make_pd):
    pd = make_pd(ideal_rig)
    full = simulate(ideal_rig, pd, Scenario(duration=1.0))
    keep = Save(channels=("z", "u"), every=10)
    small = simulate(ideal_rig, pd, Scenario(duration=1.0), save=keep)
    assert tuple(small.channels) == ("z", "u")
    assert np.array_equal(small.time, full.time[::10])
    assert np.array_equal(small.z, full.z[:, ::10])
    for name, values in full.metrics.as_dict().items():  # metrics come from every sample
        assert np.array_equal(getattr(small.metrics, name), values)
    with pytest.raises(AttributeError, match="'i' was not saved"):
        _ = small.i


@pytest.mark.parametrize(
    ("kwargs", "scenario", "match"),
    [
        ({"substeps": 0}, Scenario(duration=1.0), "^substeps must be a whole number >= 1"),
        ({}, Scenario(duration=0.4), "^duration must exceed the rig's control start"),
        ({}, Scenario(duration=1.0, setpoint=6e-3), r"^setpoint must be a position within"),
        ({}, Scenario(duration=1.0, steps=[(0.7, -1e-3)]), r"^steps\[0\] must be a position"),
        ({"save": ("xm",)}, Scenario(duration=1.0), "^save channel 'xm' needs a controller"),
        ({"save": ("w",)}, Scenario(duration=1.0), "^save channel must be one of"),
    ],
)
def test_bad_arguments_name_themselves(ideal_rig, kwargs, scenario, match, make_pd):
    with pytest.raises(MaglevError, match=match):
        simulate(ideal_rig, make_pd(ideal_rig), scenario, **kwargs)


def test_batch_sizes_must_agree(ideal_rig, make_pd):
    pd = make_pd(ideal_rig, kp=[1e2, 1.1e2, 1.2e2])
    with pytest.raises(MaglevError, match="batch size must be 1 or 3"):
        simulate(ideal_rig, pd, Scenario(duration=1.0, setpoint=[1e-3, 1.2e-3]))


def test_a_run_shorter_than_the_window_that_lifted_is_not_fell(ideal_rig, make_pd):
    """The final window reaches back before lift-off: resting then is not a fall."""
    pd = make_pd(ideal_rig)
    short = simulate(ideal_rig, pd, Scenario(duration=1.2, setpoint=1e-3))
    assert short.z[0, -1] > 0.9e-3
    assert short.outcome[0] == "levitating"
