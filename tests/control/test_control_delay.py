"""Design with computation delay: the designed loop is the loop with the delay in it."""

import control
import numpy as np
import pytest
from control_helpers import I0, TS, U_MAX, Z0, A, B, zoh_plant

from maglevkit.control.design import closed_loop, design
from maglevkit.errors import MaglevError


def delayed_loop(controller, r, delay):
    """The linear plant around (Z0, I0) with ``controller.update``; commands act ``delay``
    samples late (a queue, written independently of the design's state-space)."""
    phi, g_u, _ = zoh_plant(A, B)
    x = np.zeros(2)
    controller.reset(1, Z0)
    pending = [I0] * delay
    z = np.empty(len(r))
    for k in range(len(r)):
        z[k] = x[0] + Z0
        pending.append(controller.update(z[k], r[k])[0])
        x = phi @ x + g_u * (pending.pop(0) - I0)
    return z


@pytest.mark.parametrize("delay", [1, 2])
def test_closed_loop_with_delay_matches_an_explicit_delayed_loop(delay):
    loops = design(Z0, I0, A, B, TS, U_MAX, delay_samples=delay).loops
    for name in ("pd", "tdc-fd"):
        ctrl = loops[name].controller.copy()
        n, step = 400, 1e-4
        z = delayed_loop(ctrl, np.full(n, Z0 + step), delay)
        ref = control.forced_response(
            closed_loop(loops[name].controller, A, B, delay),
            T=np.arange(n) * TS,
            U=np.full(n, step),
        ).outputs
        np.testing.assert_allclose(z - Z0, ref, rtol=0, atol=1e-9)


def test_delay_changes_the_design_and_is_validated():
    plain = design(Z0, I0, A, B, TS, U_MAX).loops["pd"]
    late = design(Z0, I0, A, B, TS, U_MAX, delay_samples=1).loops["pd"]
    assert late.stable and late.margins.phase < plain.margins.phase
    assert late.poles_z.size == plain.poles_z.size + 1  # one more state: the held command
    with pytest.raises(MaglevError, match="delay_samples must be a whole number >= 0"):
        design(Z0, I0, A, B, TS, U_MAX, delay_samples=-1)
