"""TDC and its estimators on the linear plant: observer rates, tracking, robustness."""

import numpy as np
import pytest
from control_helpers import TS, Z0, A, B, run_linear

from maglevkit.control.reference import zoh

#: A 0.2 mm command step at 0.5 s, and a disturbance from 2 s on, in a 6 s run.
N, STEP_AT, DIST_AT, STEP = 6000, 500, 2000, 0.2e-3
#: Plant cases: (a, b, unknown acceleration m/s^2). A constant force of 2 m/s^2 (20 % of g);
#: a mass 30 % heavier or lighter: a and b scale by m/m_true and the unbalanced weight acts.
CASES = {
    "nominal": (A, B, 0.0),
    "force": (A, B, 2.0),
    "mass+30%": (A / 1.3, B / 1.3, -0.3 / 1.3 * 9.81),
    "mass-30%": (A / 0.7, B / 0.7, 0.3 / 0.7 * 9.81),
}


def tracking_error(controller, a, b, d):
    r = np.full(N, Z0)
    r[STEP_AT:] += STEP
    dist = np.zeros(N)
    dist[DIST_AT:] = d
    z, _, u, states = run_linear(controller, r, a=a, b=b, d=dist)
    return states[:, controller.reference_slots[0]] - z, u


def test_observer_error_decays_at_the_designed_pole(paper_design):
    """Measurements that follow the model: the velocity error shrinks by lam each sample."""
    tdc = paper_design.loops["tdc"].controller.copy()
    lam = np.exp(paper_design.specs.observer_pole * TS)
    phi, gamma = zoh(4.5**2, 2 * 0.89 * 4.5, 4.5**2, TS)
    x = np.array([Z0, 0.0])
    tdc.reset(1, Z0)
    state = tdc.state
    state[0, 1] = 0.05  # a wrong initial velocity estimate, m/s
    tdc.set_state(state)
    errors = []
    for k in range(40):
        r = Z0 + STEP * (k >= 5)
        tdc.update(x[0], r)
        errors.append(x[1] - tdc.state[0, 1])
        x = phi @ x + gamma * r
    ratios = np.array(errors[1:]) / np.array(errors[:-1])
    np.testing.assert_allclose(ratios, lam, rtol=1e-9)


def test_paper_tdc_follows_the_reference_model_on_the_nominal_plant(paper_design):
    err, u = tracking_error(paper_design.loops["tdc"].controller.copy(), *CASES["nominal"])
    assert np.max(np.abs(err)) < 15e-6  # m, on a 0.2 mm step
    assert np.max(np.abs(err[-500:])) < 1e-7
    assert np.all(u >= 0.0)


def test_paper_tdc_needs_the_exact_spring_cancellation(paper_design):
    """With the model-based acceleration estimate a 2 % loss of loop gain destabilizes it."""
    assert paper_design.loops["tdc"].margins.gain_lower > 0.98


@pytest.mark.parametrize("name", ["tdc-fd", "tdc-obs-rate"])
@pytest.mark.parametrize("case", list(CASES))
def test_true_acceleration_tdc_is_robust_to_force_and_mass_errors(paper_design, name, case):
    """A 2 m/s^2 force or a 30 % mass error from 2 s on: a transient, then no error.

    The estimation pole (200 rad/s) lags the model's acceleration by about 5 ms, 3 % of the
    0.2 mm step; a sudden disturbance of 2-3 m/s^2 is removed at the error poles (20 rad/s).
    """
    err, u = tracking_error(paper_design.loops[name].controller.copy(), *CASES[case])
    assert np.max(np.abs(err[:DIST_AT])) < 10e-6  # m: before the disturbance
    assert np.max(np.abs(err[DIST_AT:])) < 0.5e-3  # m: the transient it causes
    assert np.max(np.abs(err[-500:])) < 1e-9  # m: removed in the end
    assert np.all((u >= 0.0) & (u <= 7.66))


def test_observer_rate_is_the_true_acceleration_half_a_sample_late(paper_design):
    """A sinusoid that follows the reference model: the rate converges to x''(t - Ts/2)."""
    tdc = paper_design.loops["tdc-obs-rate"].controller.copy()
    w, amp, n = 10.0, 0.2e-3, 600  # rad/s, m, samples
    a_m1, a_m2 = 4.5**2, 2 * 0.89 * 4.5
    t = np.arange(n) * TS
    x = Z0 + amp * np.sin(w * t)
    # The command under which the model moves exactly along x (b_m = a_m1), held per sample:
    # its value at mid-sample drives the model to second order in Ts.
    tm = t + TS / 2
    r = Z0 + amp * ((a_m1 - w**2) * np.sin(w * tm) + a_m2 * w * np.cos(w * tm)) / a_m1
    tdc.reset(1, x[0])
    rates, v_prev = [], tdc.state[0, 1]
    for k in range(n):
        tdc.update(x[k], r[k])
        v = tdc.state[0, 1]
        rates.append((v - v_prev) / TS)
        v_prev = v
    late = slice(100, n)  # the initial velocity error has decayed as exp(-300 t)
    truth = -amp * w**2 * np.sin(w * (t - TS / 2))
    assert np.max(np.abs(np.array(rates)[late] - truth[late])) < 0.01 * amp * w**2
    # Without the half-sample lag the mismatch is w Ts / 2 = 0.5 % of the amplitude larger.
    assert np.max(np.abs(np.array(rates)[late] - truth[late])) < np.max(
        np.abs(np.array(rates)[late] + amp * w**2 * np.sin(w * t[late]))
    )


def test_model_following_pd_keeps_a_steady_state_error_with_extra_mass(paper_design):
    err, _ = tracking_error(paper_design.loops["mpd"].controller.copy(), *CASES["mass+30%"])
    assert np.max(np.abs(err[-500:])) > 1e-3
