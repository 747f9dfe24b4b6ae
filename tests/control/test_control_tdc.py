"""TDC and its estimators on the linear plant: observer rate, tracking, robustness."""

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


@pytest.mark.parametrize("case", list(CASES))
def test_difference_tdc_is_robust_to_force_and_mass_errors(paper_design, case):
    err, u = tracking_error(paper_design.loops["tdc-fd"].controller.copy(), *CASES[case])
    assert np.max(np.abs(err[:DIST_AT])) < 0.5e-6  # m: before the disturbance
    assert np.max(np.abs(err[DIST_AT:])) < 60e-6  # m: the transient it causes
    assert np.max(np.abs(err[-500:])) < 1e-9  # m: removed in the end
    assert np.all((u >= 0.0) & (u <= 7.66))


def test_model_following_pd_keeps_a_steady_state_error_with_extra_mass(paper_design):
    err, _ = tracking_error(paper_design.loops["mpd"].controller.copy(), *CASES["mass+30%"])
    assert np.max(np.abs(err[-500:])) > 1e-3
