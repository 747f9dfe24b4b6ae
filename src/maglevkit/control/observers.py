"""Velocity and acceleration estimates from the measured position.

Two estimators, shared by the controllers as compiled functions:

**The reduced-order observer** (paper eq. 18-20, corrected). The observer is built on the
reference model (eq. 18): position ``x_a = y`` measured, velocity ``x_b`` estimated. In the
paper's continuous form, with ``x_c = x_b_hat - K y``::

    x_c' = -(a_m2 + K) x_b_hat - a_m1 y + b_m r

so the estimation error obeys ``e_b' = -(a_m2 + K) e_b`` while the measured motion follows
the model. The paper prints both the velocity and the acceleration estimate as ``x_b_hat``
(misprint 4 of ``paper/NOTES.md``): here ``x_b_hat`` is the velocity estimate, and the
acceleration estimate is the model's acceleration at the measured position and estimated
velocity, ``a_hat = -a_m2 x_b_hat - a_m1 y + b_m r``.

The discrete observer is the exact sampled-data counterpart: the same structure
``x_b_hat(k) = x_c(k) + ell y(k)`` on the zero-order-hold model ``Phi, Gamma``::

    x_c(k) = lam x_b_hat(k-1) + (Phi21 - ell Phi11) y(k-1) + (Gamma2 - ell Gamma1) r(k-1)

with ``lam = Phi22 - ell Phi12``. The gain ``ell`` (1/s) puts the error pole at
``lam = exp(-(a_m2 + K) Ts)``, the exact image of the paper's continuous pole, so the error
decays as ``lam**k`` for measurements that follow the model. ``ell -> K`` as ``Ts -> 0``.

Packed layout (``OBSERVER_SIZE`` = 4 columns): ``ell (1/s), lam, c_y (1/s), c_r (1/s)``.

**The filtered finite difference** (the alternative for TDC, and the PD's derivative):
``d(k) = alpha d(k-1) + (1 - alpha) (x(k) - x(k-1)) / Ts``, a backward difference through a
first-order low-pass of bandwidth ``w_f`` (rad/s), ``alpha = exp(-w_f Ts)``. Applied once to
``y`` it gives a velocity, applied again to that velocity an acceleration.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from maglevkit.control.base import batch_length, per_run
from maglevkit.errors import MaglevError
from maglevkit.validate import positive

#: Number of packed parameter columns of the reduced-order observer.
OBSERVER_SIZE = 4


def observer_params(reference: np.ndarray, gain: Any, sample_time: float) -> np.ndarray:
    """The packed observer parameters, (m, 4).

    Parameters
    ----------
    reference : numpy.ndarray (m, 9)
        Packed reference-model parameters from
        :func:`maglevkit.control.reference.reference_params`.
    gain : float or array_like (m,)
        The paper's observer gain K, 1/s; the error pole is ``-(a_m2 + K)`` rad/s and must
        be stable, ``K > -a_m2``.
    sample_time : float
        Ts, s.
    """
    k = per_run("observer_gain", gain)
    batch_length({"observer_gain": k, "reference": reference})
    k, a_m2 = np.broadcast_arrays(k, reference[:, 1])
    rate = a_m2 + k
    for idx in np.flatnonzero(~(rate > 0))[:1]:
        raise MaglevError(
            f"observer_gain must be > -a_m2 = {-a_m2[idx]:g} 1/s so that the observer pole "
            f"-(a_m2 + K) is stable; got {k[idx]:g}"
        )
    lam = np.exp(-rate * sample_time)
    phi11, phi12, phi21, phi22 = (reference[:, c] for c in (3, 4, 5, 6))
    g1, g2 = reference[:, 7], reference[:, 8]
    ell = (phi22 - lam) / phi12
    return np.column_stack([ell, lam, phi21 - ell * phi11, g2 - ell * g1])


@njit
def observer_velocity(q, j, xb_prev, y_prev, r_prev, y):
    """The observer's velocity estimate ``x_b_hat(k)`` (m/s).

    From the previous estimate ``xb_prev`` (m/s), previous reading ``y_prev`` (m) and
    command ``r_prev`` (m), and the new reading ``y`` (m); observer parameters at ``q[j:]``.
    """
    xc = q[j + 1] * xb_prev + q[j + 2] * y_prev + q[j + 3] * r_prev
    return xc + q[j] * y


@njit
def observer_rate(inv_ts, xb_prev, xb):
    """The rate of the observer's velocity estimate, ``(x_b_hat(k) - x_b_hat(k-1)) / Ts``.

    An acceleration estimate (m/s^2) from ``inv_ts = 1/Ts`` (1/s) and the previous and new
    velocity estimates ``xb_prev``, ``xb`` (m/s). It is the mean of ``d x_b_hat/dt`` over
    the last sample, so it includes the innovation ``K (y' - x_b_hat)`` that the model's
    acceleration ``a_hat`` leaves out; for measurements that follow the model it is the
    true mean acceleration over that sample (half a sample of lag).
    """
    return (xb - xb_prev) * inv_ts


def difference_coefficient(
    bandwidth: Any, sample_time: float, name: str = "filter_bandwidth"
) -> np.ndarray:
    """``alpha = exp(-w_f Ts)`` of the filtered difference, (1,) or (n,).

    Parameters
    ----------
    bandwidth : float or array_like (n,)
        The low-pass bandwidth ``w_f``, rad/s, > 0.
    sample_time : float
        Ts, s.
    name : str
        The parameter's name in error messages.
    """
    return np.exp(-per_run(name, bandwidth, positive) * sample_time)


@njit
def filtered_difference(alpha, inv_ts, x_prev, x, d_prev):
    """One step of the filtered backward difference: the new derivative estimate.

    ``alpha`` is ``exp(-w_f Ts)``, ``inv_ts`` is ``1/Ts`` (1/s), ``x_prev`` and ``x`` the
    previous and new samples, ``d_prev`` the previous derivative estimate.
    """
    return alpha * d_prev + (1.0 - alpha) * (x - x_prev) * inv_ts
