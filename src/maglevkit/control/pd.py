"""PD control (paper eq. 8, sign corrected) and the model-following ("modified") PD.

The paper prints eq. (8) as ``u = kp (z_d - z) + kD z'``. With ``kD > 0`` that derivative
term pushes the magnet the way it already moves, which destabilizes the rig: misprint 1 of
``paper/NOTES.md``. The corrected law, around the operating current ``i0``, is::

    u = i0 + kp (r - y) - kD v_hat,      limited to [u_min, u_max]

with ``v_hat`` a filtered backward difference of the measured position ``y`` (so the
derivative acts on the measurement, as damping, and a step of ``r`` kicks nothing).

The modified PD (section 4: "similar to model-following control") applies the same gains
to the error from the reference model's state ``(x_m, v_m)``, the same model as TDC's::

    u = i0 + kp (x_m - y) + kD (v_m - v_hat),   limited to [u_min, u_max]

Neither has integral action, so neither needs anti-windup: the limits only clip.

Parameter layout of :class:`PD` (7 columns)::

    0 i0 (A)   1 kp (A/m)   2 kD (A s/m)   3 alpha (derivative filter)   4 1/Ts (1/s)
    5 u_min (A)   6 u_max (A)

:class:`ModelFollowingPD` appends the 9 reference-model columns at offset 7
(:mod:`maglevkit.control.reference`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from maglevkit.control.base import Controller, batch_length, limit, pack, per_run
from maglevkit.control.observers import difference_coefficient, filtered_difference
from maglevkit.control.reference import (
    PAPER_OMEGA_N,
    PAPER_ZETA,
    reference_advance,
    reference_params,
)
from maglevkit.errors import MaglevError
from maglevkit.validate import finite, non_negative, positive


def limits(u_min: Any, u_max: Any) -> tuple[np.ndarray, np.ndarray]:
    """Checked command limits (A): ``u_min`` finite, ``u_max > u_min`` (``inf`` allowed)."""
    lo = per_run("u_min", u_min)
    hi = per_run("u_max", u_max, lambda name, x: _above(name, x, -math.inf))
    batch_length({"u_min": lo, "u_max": hi})
    lo_b, hi_b = np.broadcast_arrays(lo, hi)
    for idx in np.flatnonzero(~(hi_b > lo_b))[:1]:
        raise MaglevError(f"u_max must be > u_min = {lo_b[idx]:g} A; got {hi_b[idx]:g}")
    return lo, hi


def _above(name: str, x: float, bound: float) -> float:
    if math.isnan(x) or not x > bound:
        raise MaglevError(f"{name} must be a number > {bound:g}; got {x!r}")
    return x


@njit
def pd_current(p, y, v, x_target, v_target):
    """``i0 + kp (x_target - y) + kD (v_target - v)``, limited (A); PD columns at ``p[0:7]``."""
    return limit(p[0] + p[1] * (x_target - y) + p[2] * (v_target - v), p[5], p[6])


@njit
def _measure_velocity(p, s, y):
    """Update ``s[0] = y_prev``, ``s[1] = v_hat`` with the new reading ``y``; return v_hat."""
    v = filtered_difference(p[3], p[4], s[0], y, s[1])
    s[0] = y
    s[1] = v
    return v


@njit
def _pd_kernel(p, s, y, r):
    v = _measure_velocity(p, s, y)
    return pd_current(p, y, v, r, 0.0)


@njit
def _mpd_kernel(p, s, y, r):
    reference_advance(p, 7, s, 2, s[4])
    s[4] = r
    v = _measure_velocity(p, s, y)
    return pd_current(p, y, v, s[2], s[3])


class PD(Controller):
    """PD control with a filtered derivative on the measurement (eq. 8, sign corrected).

    Parameters
    ----------
    sample_time : float
        Ts, s.
    i0 : float or array_like (n,)
        Operating current, A (the equilibrium current at the design point).
    kp : float or array_like (n,)
        Proportional gain, A/m, > 0.
    kd : float or array_like (n,)
        Derivative gain, A s/m, >= 0.
    derivative_bandwidth : float or array_like (n,)
        Bandwidth of the derivative's first-order filter, rad/s.
    u_max : float or array_like (n,)
        Upper command limit, A (the rig's maximum current).
    u_min : float or array_like (n,)
        Lower command limit, A; 0 for a unipolar amplifier.

    Notes
    -----
    State columns: ``y_prev`` (m, the last reading), ``v_hat`` (m/s, filtered velocity).
    :meth:`reset` starts at rest at the first reading.
    """

    name = "pd"
    kernel = _pd_kernel
    state_names = ("y_prev", "v_hat")
    limit_columns = (5, 6)

    def __init__(
        self,
        sample_time: float,
        *,
        i0: Any,
        kp: Any,
        kd: Any,
        derivative_bandwidth: Any,
        u_max: Any,
        u_min: Any = 0.0,
    ) -> None:
        super().__init__(sample_time)
        lo, hi = limits(u_min, u_max)
        self._columns: dict[str, Any] = {
            "i0": per_run("i0", i0, finite),
            "kp": per_run("kp", kp, positive),
            "kd": per_run("kd", kd, non_negative),
            "derivative_bandwidth": difference_coefficient(
                derivative_bandwidth, sample_time, "derivative_bandwidth"
            ),
            "inv_ts": np.array([1.0 / self.sample_time]),
            "u_min": lo,
            "u_max": hi,
        }
        self._params = pack(self._columns)
        self.reset()

    def _param_matrix(self) -> np.ndarray:
        return self._params

    def _initial_state(self, y0: np.ndarray) -> np.ndarray:
        return np.column_stack([y0, np.zeros_like(y0)])


class ModelFollowingPD(PD):
    """The modified PD: PD on the error from the reference model's state (section 4).

    Parameters
    ----------
    sample_time, i0, kp, kd, derivative_bandwidth, u_max, u_min
        As for :class:`PD`.
    omega_n : float or array_like (n,)
        Reference-model natural frequency, rad/s (paper: 4.5).
    zeta : float or array_like (n,)
        Reference-model damping ratio (paper: 0.89).

    Notes
    -----
    State columns: ``y_prev`` (m), ``v_hat`` (m/s), ``x_m`` (m), ``v_m`` (m/s), ``r_prev``
    (m, the command the model integrates over the next sample). After an update at sample
    k, ``x_m, v_m`` are the model's state at sample k (the values the command used).
    :meth:`reset` starts the model at rest at the first reading.
    """

    name = "mpd"
    kernel = _mpd_kernel
    state_names = ("y_prev", "v_hat", "x_m", "v_m", "r_prev")
    reference_slots = (2, 3)

    def __init__(
        self,
        sample_time: float,
        *,
        i0: Any,
        kp: Any,
        kd: Any,
        derivative_bandwidth: Any,
        u_max: Any,
        u_min: Any = 0.0,
        omega_n: Any = PAPER_OMEGA_N,
        zeta: Any = PAPER_ZETA,
    ) -> None:
        super().__init__(
            sample_time,
            i0=i0,
            kp=kp,
            kd=kd,
            derivative_bandwidth=derivative_bandwidth,
            u_max=u_max,
            u_min=u_min,
        )
        self._columns["reference"] = reference_params(omega_n, zeta, self.sample_time)
        self._params = pack(self._columns)
        self.reset()

    def _initial_state(self, y0: np.ndarray) -> np.ndarray:
        zero = np.zeros_like(y0)
        return np.column_stack([y0, zero, y0, zero, y0])
