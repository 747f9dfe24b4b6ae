"""The reference model: ZOH-exact against python-control's continuous step response."""

import control
import numpy as np
from control_helpers import TDC_ARGS, TS

from maglevkit.control import TDC, ModelFollowingPD


def reference_statespace(omega_n: float, zeta: float) -> control.StateSpace:
    """The corrected eq. (10), ``x'' = -wn^2 x - 2 zeta wn x' + wn^2 r``, as a continuous
    python-control system: states [x_m, v_m], input r, output x_m."""
    wn2 = omega_n**2
    return control.ss([[0.0, 1.0], [-wn2, -2.0 * zeta * omega_n]], [[0.0], [wn2]],
                      [[1.0, 0.0]], [[0.0]])


def test_reference_step_matches_continuous_model_at_the_samples():
    c = ModelFollowingPD(TS, i0=0.3, kp=100.0, kD=2.0, derivative_bandwidth=500.0, u_max=5.0)
    c.reset(1, 0.0)
    n = 1500
    xm = np.empty(n)
    vm = np.empty(n)
    for k in range(n):
        c.update(0.0, 1e-3)
        xm[k], vm[k] = c.state[0, list(c.reference_slots)]
    t = np.arange(n) * TS
    ref = control.step_response(1e-3 * reference_statespace(4.5, 0.89), T=t, return_x=True)
    np.testing.assert_allclose(xm, ref.outputs, rtol=0, atol=1e-13)
    np.testing.assert_allclose(vm, ref.states[1], rtol=0, atol=1e-12)


def test_tdc_and_mpd_share_the_same_reference_model():
    tdc = TDC(TS, **{**TDC_ARGS, "u_max": 5.0})
    mpd = ModelFollowingPD(TS, i0=0.3, kp=100.0, kD=2.0, derivative_bandwidth=500.0, u_max=5.0)
    for c in (tdc, mpd):
        c.reset(1, 1e-3)
    for k in range(200):
        r = 1e-3 + 1e-4 * (k > 10)
        tdc.update(1e-3, r)
        mpd.update(1e-3, r)
    np.testing.assert_array_equal(tdc.state[0, [5, 6]], mpd.state[0, [2, 3]])
