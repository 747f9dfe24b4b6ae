"""A run's outcome from its full-resolution samples (definitions in ``docs/simulation.md``).

Each run is classified on its own, in one compiled pass over its samples, from the weakest
outcome to the strongest: ``saturated``, ``fell``, ``hit_solenoid``, ``diverged``.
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


@njit(cache=True, nogil=True, error_model="numpy")
def classify(z, u, q, stop, k_start, window, z_lo, z_hi, q_lo, q_hi, u_limits, fraction):
    """Outcome codes (indices into :data:`OUTCOMES`), (m,) int64.

    Parameters
    ----------
    z, u, q : ndarray (m, T)
        Full-resolution position m, command A and amplifier output V or A.
    stop : ndarray (m,) of int64
        The sample at which each run stopped integrating (T if it did not): diverged.
    k_start : int
        First controlled sample.
    window : int
        Samples of the final window (judged from ``max(k_start, T - window)`` on).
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
    m, n_t = z.shape
    first_last = max(k_start, n_t - window)
    codes = np.empty(m, dtype=np.int64)
    for k in range(m):
        lift_off = -1
        hit = False
        for j in range(k_start, n_t):
            if z[k, j] > z_lo and lift_off < 0:
                lift_off = j
            if z[k, j] >= z_hi:
                hit = True
        grounded = False
        pinned = 0
        row = 0 if u_limits.shape[0] == 1 else k
        for j in range(first_last, n_t):
            if z[k, j] <= z_lo and j > max(lift_off, k_start):
                grounded = True
            at_limit = _pinned(q[k, j], q_lo) or _pinned(q[k, j], q_hi)
            for c in range(u_limits.shape[1]):
                at_limit = at_limit or _pinned(u[k, j], u_limits[row, c])
            pinned += at_limit
        code = LEVITATING
        if pinned / (n_t - first_last) >= fraction:
            code = SATURATED
        if lift_off < 0 or grounded:
            code = FELL
        if hit:
            code = HIT
        if stop[k] < n_t:
            code = DIVERGED
        codes[k] = code
    return codes
