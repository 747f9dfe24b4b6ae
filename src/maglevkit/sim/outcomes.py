"""A run's outcome from its full-resolution samples (definitions in ``docs/simulation.md``).

Each run is classified on its own, in one compiled pass over its positions and its final
window's commands and outputs, from the weakest outcome to the strongest: ``saturated``,
``fell``, ``hit_solenoid``, ``diverged``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from maglevkit.sim.trajectory import OUTCOMES

LEVITATING = OUTCOMES.index("levitating")
FELL = OUTCOMES.index("fell")
HIT = OUTCOMES.index("hit_solenoid")
DIVERGED = OUTCOMES.index("diverged")
SATURATED = OUTCOMES.index("saturated")


@njit(inline="always")
def _pinned(x, limit):
    """Whether ``x`` sits at ``limit``; an infinite limit never binds."""
    return np.isfinite(limit) and abs(x - limit) <= 1e-9 * max(1.0, abs(limit))


def final_start(k_start: int, n_t: int, window: int) -> int:
    """The first sample of the final window of ``window`` samples in a run of ``n_t``
    samples controlled from sample ``k_start`` on: the samples whose ``u``, ``q``
    :func:`classify` judges."""
    return max(k_start, n_t - window)


@njit(cache=True, nogil=True, error_model="numpy")
def classify(z, u, q, stop, k_start, z_lo, z_hi, q_lo, q_hi, u_limits, fraction):
    """Outcome codes (indices into :data:`OUTCOMES`), (m,) int64.

    Parameters
    ----------
    z : ndarray (T, m)
        Full-resolution position, m (sample-major).
    u, q : ndarray (W, m)
        Command A and amplifier output V or A over the final window, the last W samples
        (from :func:`final_start` on).
    stop : ndarray (m,) of int64
        The sample at which each run stopped integrating (T if it did not): diverged.
    k_start : int
        First controlled sample.
    z_lo, z_hi : float
        The stops, m: a run that never leaves ``z_lo`` after ``k_start``, or is back on
        it in the final window after its first lift-off, fell; one that reaches ``z_hi``
        hit the solenoid.
    q_lo, q_hi : float
        The amplifier's output limits (``-inf``, ``inf`` for none).
    u_limits : ndarray (1, L) or (m, L)
        The controller's command limits, shared or per run (L = 0 when it declares none).
    fraction : float
        Share of the final window's samples at a limit from which a run is saturated.
    """
    n_t, m = z.shape
    first_last = n_t - u.shape[0]
    lift_off = np.full(m, -1, dtype=np.int64)
    hit = np.zeros(m, dtype=np.bool_)
    for j in range(k_start, n_t):  # sample by sample, the runs innermost
        for k in range(m):
            if z[j, k] > z_lo and lift_off[k] < 0:
                lift_off[k] = j
            if z[j, k] >= z_hi:
                hit[k] = True
    grounded = np.zeros(m, dtype=np.bool_)
    pinned = np.zeros(m, dtype=np.int64)
    for j in range(first_last, n_t):
        for k in range(m):
            if z[j, k] <= z_lo and j > max(lift_off[k], k_start):
                grounded[k] = True
            row = 0 if u_limits.shape[0] == 1 else k
            qj, uj = q[j - first_last, k], u[j - first_last, k]
            at_limit = _pinned(qj, q_lo) or _pinned(qj, q_hi)
            for c in range(u_limits.shape[1]):
                at_limit = at_limit or _pinned(uj, u_limits[row, c])
            pinned[k] += at_limit
    codes = np.empty(m, dtype=np.int64)
    for k in range(m):
        code = LEVITATING
        if pinned[k] / (n_t - first_last) >= fraction:
            code = SATURATED
        if lift_off[k] < 0 or grounded[k]:
            code = FELL
        if hit[k]:
            code = HIT
        if stop[k] < n_t:
            code = DIVERGED
        codes[k] = code
    return codes
