"""The reference model of the modified PD and of Time Delay Control (paper eq. 10).

The paper prints eq. (10) as ``x_m' = -a_m1 x_m - a_m2 x_m' + b_m r``; its left side is the
model's *acceleration* (misprint 3 of ``paper/NOTES.md``). The corrected form used here is::

    x_m'' = -a_m1 x_m - a_m2 x_m' + b_m r,   a_m1 = wn**2, a_m2 = 2 zeta wn, b_m = a_m1

(unit DC gain). In the controllers it is discretized exactly for a command held over each
sample (zero-order hold), so its sampled step response equals the continuous one at the
sample instants.

The packed slots (:data:`REFERENCE_SLOTS`, part of the parameter vector of each law with a
reference model) hold the coefficients and ``Phi, Gamma`` of
``[x_m, v_m](k+1) = Phi [x_m, v_m](k) + Gamma r(k)``. The compiled helpers take the law's
index tuples, ``P`` (parameters) and ``S`` (state), and read the slots by name.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from scipy.linalg import expm

from maglevkit.control.law import batch_length, per_run
from maglevkit.validate import positive

#: The reference model's slots in a law's packed parameters: (name, unit, meaning).
REFERENCE_SLOTS = (
    ("a_m1", "1/s^2", "reference model a_m1 = omega_n^2"),
    ("a_m2", "1/s", "reference model a_m2 = 2 zeta omega_n"),
    ("b_m", "1/s^2", "reference model b_m = a_m1 (unit DC gain)"),
    ("phi11", "", "reference model ZOH transition Phi[0, 0]"),
    ("phi12", "s", "reference model ZOH transition Phi[0, 1]"),
    ("phi21", "1/s", "reference model ZOH transition Phi[1, 0]"),
    ("phi22", "", "reference model ZOH transition Phi[1, 1]"),
    ("gamma1", "", "reference model ZOH input Gamma[0]"),
    ("gamma2", "1/s", "reference model ZOH input Gamma[1]"),
)

#: The paper's reference model (section 4): natural frequency, rad/s.
PAPER_OMEGA_N = 4.5
#: The paper's reference model (section 4): damping ratio.
PAPER_ZETA = 0.89


def coefficients(omega_n: Any, zeta: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The coefficients ``a_m1 = wn^2`` (1/s^2), ``a_m2 = 2 zeta wn`` (1/s), ``b_m = a_m1``.

    Parameters
    ----------
    omega_n : float or array_like (n,)
        Natural frequency, rad/s, > 0.
    zeta : float or array_like (n,)
        Damping ratio, > 0.

    Returns
    -------
    a_m1, a_m2, b_m : numpy.ndarray (1,) or (n,)
    """
    wn = per_run("omega_n", omega_n, positive)
    z = per_run("zeta", zeta, positive)
    batch_length({"omega_n": wn, "zeta": z})
    wn, z = np.broadcast_arrays(wn, z)
    a_m1 = wn**2
    return a_m1, 2.0 * z * wn, a_m1.copy()


def zoh(a_m1: float, a_m2: float, b_m: float, sample_time: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization of the model: ``Phi`` (2, 2) and ``Gamma`` (2,)."""
    m = np.zeros((3, 3))
    m[0, 1] = 1.0
    m[1, 0], m[1, 1], m[1, 2] = -a_m1, -a_m2, b_m
    e = expm(m * sample_time)
    return e[:2, :2], e[:2, 2]


def reference_columns(omega_n: Any, zeta: Any, sample_time: float) -> dict[str, np.ndarray]:
    """The reference model's packed slots (:data:`REFERENCE_SLOTS`), each (1,) or (n,).

    Parameters
    ----------
    omega_n : float or array_like (n,)
        Natural frequency, rad/s.
    zeta : float or array_like (n,)
        Damping ratio.
    sample_time : float
        Ts, s.
    """
    a_m1, a_m2, b_m = coefficients(omega_n, zeta)
    rows = []
    for c1, c2, cb in zip(a_m1, a_m2, b_m, strict=True):
        phi, gamma = zoh(c1, c2, cb, sample_time)
        rows.append([c1, c2, cb, *phi.ravel(), *gamma])
    table = np.array(rows)
    return {name: table[:, k] for k, (name, _, _) in enumerate(REFERENCE_SLOTS)}


@njit
def model_acceleration(p, P, x, v, r):
    """The model's acceleration ``-a_m1 x - a_m2 v + b_m r`` (m/s^2) at position ``x`` m,
    velocity ``v`` m/s and command ``r`` m; ``P`` indexes the law's packed slots."""
    return -p[P.a_m1] * x - p[P.a_m2] * v + p[P.b_m] * r


@njit
def reference_advance(p, P, s, S, r):
    """Advance the model state ``s[S.x_m], s[S.v_m]`` by one sample under the command ``r``."""
    x = s[S.x_m]
    v = s[S.v_m]
    s[S.x_m] = p[P.phi11] * x + p[P.phi12] * v + p[P.gamma1] * r
    s[S.v_m] = p[P.phi21] * x + p[P.phi22] * v + p[P.gamma2] * r
