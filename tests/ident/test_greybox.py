"""Grey-box identification: the replay repeats the simulator, and a fit of simulated noisy
logs recovers the parameters the logs were made with, within the errors it reports."""

from pathlib import Path

import numpy as np
import pytest

from maglevkit.control.design import default_controllers
from maglevkit.errors import MaglevError
from maglevkit.experiments.paper import controllers
from maglevkit.ident import Log, fit_log
from maglevkit.ident.greybox import at_rails, segments
from maglevkit.plant import Rig, kernels
from maglevkit.sim import Scenario, simulate
from maglevkit.sim.replay import replay

#: Set-point steps that move the magnet across 1-1.8 mm after it has lifted off, m.
STEPS = ((1.5, 1.6e-3), (2.2, 1.0e-3), (2.9, 1.8e-3))
SETPOINT = 1.2e-3


def _logs(rig, seeds, duration=3.5):
    pd = controllers(rig)["pd"]
    steps = tuple(s for s in STEPS if s[0] < duration)
    sc = Scenario(duration=duration, setpoint=SETPOINT, steps=steps, seed=np.asarray(seeds))
    traj = simulate(rig, pd, sc)
    assert np.all(traj.outcome == "levitating")
    return traj, [Log(traj.time, traj.y[k], traj.u[k]) for k in range(len(seeds))]


def test_the_replay_repeats_the_simulator():
    """Noise-free, unquantized: replayed from the simulator's own states with its commands,
    every segment reads what the simulator read, to 1e-12 m (the same arithmetic)."""
    rig = Rig.paper().with_(**{"sensor.noise_std": 0.0, "adc.quantize": False})
    traj, (log,) = _logs(rig, [0])
    starts = segments(rig, log.reading, np.ones(log.time.size, bool), 50, 1000, log.time.size)
    assert starts.size > 20
    x0 = np.stack([traj.z[0, starts], traj.v[0, starts], traj.i[0, starts]], axis=1)
    args = (rig.sensor_params(), rig.actuator_params(), rig.plant_params())
    y = replay(*args, False, 0.0, 5e-3, 1e-3, 4, 0, traj.u[0], starts, 50, x0)
    expected = np.stack([traj.y[0, k : k + 50] for k in starts])
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-12)


#: How many standard errors a recovered value may lie from the truth: 3 (a two-sided
#: 99.7 % band for a Gaussian estimate).
K = 3.0


def test_a_fit_recovers_the_parameters_within_its_errors():
    """The paper rig with its 1 mV sensor noise and 12-bit A/D; PD steps 1-1.8 mm. Fitting
    eq. (3)'s C and the coil inductance from a start 6 % and 23 % off, on four seeds: each
    value within K standard errors of the truth, and each error small (< 1 % of C, < 10 %
    of L) so the band is a real test."""
    rig = Rig.paper()
    truth = np.array([rig.force.C, rig.coil.inductance])
    start = rig.with_(**{"force.C": 0.019, "coil.inductance": 2.5e-3})
    _, logs = _logs(rig, [0, 1, 2, 3])
    for log in logs:
        fit = fit_log(log, start, ["force.C", "coil.inductance"], start=1.0)
        assert np.all(np.abs(fit.value - truth) <= K * fit.stderr), (fit.value, fit.stderr)
        assert np.all(fit.stderr < [0.01 * truth[0], 0.1 * truth[1]])
        assert fit.rig.force.C == fit.value[0] and fit.rig.mass == rig.mass
        # The residual is the sensor's noise and the A/D's rounding, in metres: 1 mV and
        # a 1.22 mV step at about 0.36 V/mm near 1.4 mm.
        assert 2e-6 < fit.residual_rms < 4e-6


MAGNETO = Path(__file__).resolve().parents[2] / "examples" / "rigs" / "magnetoshield.toml"


def test_a_power_law_rig_is_recovered_within_its_errors():
    """The MagnetoShield example (F = Km i / y^4, the coil's back-EMF, a voltage stage, the
    Hall curve with its feedthrough, 1 mV noise, 10-bit A/D); its PD steps 3.3-3.8 mm about
    its 3.5 mm operating point, the magnet kept inside the calibrated 1.5-5 mm (a log that
    goes lower: the rail test below). Fitting Km
    and the coil inductance from a start 6 % and 7 % off, on three seeds: each value within
    K standard errors of the truth, each error small (< 0.5 % of Km, < 10 % of L)."""
    rig = Rig.from_toml(MAGNETO)
    keys = ["force.k", "coil.inductance"]
    truth = np.array([rig.force.k, rig.coil.inductance])
    start = rig.with_(**{"force.k": 1.06 * truth[0], "coil.inductance": 0.93 * truth[1]})
    steps = ((1.5, 3.3e-3), (2.2, 3.8e-3), (2.9, 3.4e-3))
    sc = Scenario(duration=3.5, setpoint=rig.design_z0, steps=steps, seed=np.arange(3))
    traj = simulate(rig, default_controllers(rig)["pd"], sc)
    assert np.all(traj.outcome == "levitating")
    aloft = traj.z[:, traj.time >= 1.0]
    assert np.all((aloft > rig.sensor.calibration.z_min) & (aloft < rig.stops.z_max))
    for k in range(3):
        fit = fit_log(Log(traj.time, traj.y[k], traj.u[k]), start, keys, start=1.0)
        assert np.all(np.abs(fit.value - truth) <= K * fit.stderr), (fit.value, fit.stderr)
        assert np.all(fit.stderr < [0.005 * truth[0], 0.1 * truth[1]])
        assert fit.rig.force.k == fit.value[0] and fit.rig.force.p == rig.force.p


def test_keys_the_log_cannot_inform_are_refused():
    rig = Rig.paper()
    _, (log,) = _logs(rig, [0], duration=2.0)
    for keys, words in [
        ([], "at least one"),
        (["force.C", "force.C"], "each parameter once"),
        (["force.linear_z0"], "does not belong to this rig.s choices"),
        (["force.colour"], "is not a rig parameter"),
        (["sample_time"], "fixed by the run"),
        (["sensor.calibration.z_min"], "fixed by the run"),
        (["force.law"], "not a real number"),
        (["sensor.noise_std"], "does not change the readings"),
    ]:
        with pytest.raises(MaglevError, match=words):
            fit_log(log, rig, keys, start=1.0)
    with pytest.raises(MaglevError, match="no stretch of 50 samples"):
        fit_log(log, rig, ["force.C"], start=0.0, stop=0.4)
    with pytest.raises(MaglevError, match="--segment must span at least 5 samples"):
        fit_log(log, rig, ["force.C"], segment=2e-3)


def _magnetoshield_logs(rig, steps, seeds=(0, 1, 2)):
    sc = Scenario(duration=3.5, setpoint=rig.design_z0, steps=steps, seed=np.asarray(seeds))
    traj = simulate(rig, default_controllers(rig)["pd"], sc)
    assert np.all(traj.outcome == "levitating")
    return traj


def test_readings_at_the_adc_rail_are_left_out_and_the_fit_recovers():
    """A MagnetoShield whose Hall output swings to 0 V (the A/D's rail, below its real low
    saturation): the PD's step to 3.0 mm drops the magnet on the ground, below the
    calibrated 1.5-5 mm, and with the lift-off current the output clips at code 0, where
    the replay (no A/D) would predict the unclipped reading. Without noise, a reading is
    marked as at the rail exactly where the sensor model at the true state gives code 0
    (below half a code); with the rig's noise, Km and L, fitted from 6 % and 7 % off, lie
    within K errors."""
    rig = Rig.from_toml(MAGNETO).with_(**{"sensor.output_min": 0.0})
    steps = ((1.5, 3.0e-3), (2.2, 4.0e-3), (2.9, 3.3e-3))
    quiet = rig.with_(**{"sensor.noise_std": 0.0})
    traj = _magnetoshield_logs(quiet, steps, (0,))
    sp = quiet.sensor_params()
    v = np.array([kernels.sensor_voltage(sp, z, i) for z, i in zip(traj.z[0], traj.i[0],
                                                                      strict=True)])
    zero = v < rig.adc.step / 2
    assert zero.sum() > 20
    np.testing.assert_array_equal(at_rails(quiet, traj.y[0], traj.u[0]), zero)
    keys = ["force.k", "coil.inductance"]
    truth = np.array([rig.force.k, rig.coil.inductance])
    start = rig.with_(**{"force.k": 1.06 * truth[0], "coil.inductance": 0.93 * truth[1]})
    traj = _magnetoshield_logs(rig, steps)
    assert np.min(traj.z[:, traj.time >= 1.0]) < rig.sensor.calibration.z_min
    for k in range(3):
        fit = fit_log(Log(traj.time, traj.y[k], traj.u[k]), start, keys, start=1.0)
        assert np.all(np.abs(fit.value - truth) <= K * fit.stderr), (fit.value, fit.stderr)
        assert np.all(fit.stderr < [0.005 * truth[0], 0.1 * truth[1]])


@pytest.mark.slow
def test_the_power_laws_k_p_and_l_are_recovered_together():
    """Km, the exponent p and L at once (corr(k, p) near -1), from 6 %, 0.1 and 7 % off:
    the staged start (each alone, then together) reaches the truth within K errors, where
    a joint start ran to L = 0.1 H with k and p 5 errors off."""
    rig = Rig.from_toml(MAGNETO)
    keys = ["force.k", "force.p", "coil.inductance"]
    truth = np.array([rig.force.k, rig.force.p, rig.coil.inductance])
    start = rig.with_(**{"force.k": 1.06 * truth[0], "force.p": truth[1] - 0.1,
                         "coil.inductance": 0.93 * truth[2]})
    traj = _magnetoshield_logs(rig, ((1.5, 3.3e-3), (2.2, 3.8e-3), (2.9, 3.4e-3)), (0, 1))
    for k in range(2):
        fit = fit_log(Log(traj.time, traj.y[k], traj.u[k]), start, keys, start=1.0)
        assert np.all(np.abs(fit.value - truth) <= K * fit.stderr), (fit.value, fit.stderr)
        assert np.all(fit.stderr < [0.05 * truth[0], 0.01 * truth[1], 0.1 * truth[2]])
