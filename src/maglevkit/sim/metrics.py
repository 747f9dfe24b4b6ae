"""Step-response metrics of a run, for the response after control start.

All metrics use the true position z (not the measurement) over the window
``t >= start``, where ``start`` is the control start. With ``z0 = z(start)`` the initial
value, ``zf`` the final value (the mean of z over the last ``final_window`` seconds) and
``dz = zf - z0`` the step size:

settling time
    ``t_s - start``, where ``t_s`` is the first sample after which every sample satisfies
    ``|z - zf| < threshold * |dz|`` (2 % by default). ``inf`` if the last sample is outside
    the band. This is :func:`control.step_info`'s definition applied to ``z - z0`` on the
    time axis ``t - start`` with ``yfinal = zf - z0`` (the band relative to the final value
    of the response measured from its start, which is the step size).
overshoot
    ``100 * max(0, max(sign(dz) * (z - zf))) / |dz|`` %, 0 when ``dz == 0``.
steady-state error
    ``rf - zf`` m, with ``rf`` the mean reference over the same final window.
IAE
    ``sum(|r - z|) * Ts`` over the window, m·s (rectangle rule, the samples being the
    held values of a sampled-data loop).
peak current
    ``max |i|`` over the window, A.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from maglevkit.errors import MaglevError
from maglevkit.validate import in_range, positive

#: The metric names, in the order :class:`Metrics` holds them.
METRIC_NAMES = (
    "settling_time",
    "overshoot",
    "steady_state_error",
    "iae",
    "peak_current",
    "final_value",
)

#: The unit of each metric (SI, except the overshoot in % of the step).
METRIC_UNITS = {
    "settling_time": "s",
    "overshoot": "%",
    "steady_state_error": "m",
    "iae": "m s",
    "peak_current": "A",
    "final_value": "m",
}


@dataclass(frozen=True)
class Metrics:
    """Per-run step-response metrics, each of shape (n,).

    Attributes
    ----------
    settling_time : ndarray
        s from the window start; ``inf`` when the response never settles.
    overshoot : ndarray
        % of the step size.
    steady_state_error : ndarray
        Final reference minus final position, m.
    iae : ndarray
        Integral of the absolute tracking error, m·s.
    peak_current : ndarray
        A.
    final_value : ndarray
        Mean position over the final window, m.
    """

    settling_time: np.ndarray
    overshoot: np.ndarray
    steady_state_error: np.ndarray
    iae: np.ndarray
    peak_current: np.ndarray
    final_value: np.ndarray

    def __getitem__(self, index) -> Metrics:
        """The metrics of some runs, still as arrays: ``m[k]`` has shape (1,)."""
        index = [index] if isinstance(index, (int, np.integer)) else index
        return Metrics(*(getattr(self, f.name)[index] for f in fields(self)))

    def as_dict(self) -> dict[str, np.ndarray]:
        """``{name: (n,) array}`` in :data:`METRIC_NAMES` order."""
        return {name: getattr(self, name) for name in METRIC_NAMES}

    @classmethod
    def concatenate(cls, parts: list[Metrics]) -> Metrics:
        """Join the metrics of consecutive groups of runs."""
        return cls(*(np.concatenate([getattr(p, name) for p in parts]) for name in METRIC_NAMES))


def step_metrics(
    t: np.ndarray,
    z: np.ndarray,
    r: np.ndarray,
    i: np.ndarray,
    *,
    start: float,
    threshold: float = 0.02,
    final_window: float = 0.2,
) -> Metrics:
    """Step-response metrics of runs sampled on a uniform grid (module docstring).

    Parameters
    ----------
    t : ndarray (T,)
        Sample times, s, uniformly spaced.
    z, r, i : ndarray (n, T) or (T,)
        True position m, reference m and coil current A (broadcast against each other).
    start : float
        Window start (the control start), s; must leave at least one sample.
    threshold : float
        Settling band as a fraction of the step size (0, 1).
    final_window : float
        Length of the window whose mean gives the final values, s (> 0).

    Returns
    -------
    Metrics
        Arrays of shape (n,) (n = 1 for 1-D input).
    """
    threshold = in_range("threshold", threshold, 0.0, 1.0)
    final_window = positive("final_window", final_window)
    t = np.asarray(t, dtype=float)
    z, r, i = np.broadcast_arrays(*(np.atleast_2d(np.asarray(a, dtype=float)) for a in (z, r, i)))
    ts = t[1] - t[0] if t.size > 1 else 1.0
    tol = 1e-9 * ts
    after = t >= start - tol
    if not after.any():
        raise MaglevError(f"start must leave at least one sample; got {start!r} s")
    # The window and its final part are tails of the grid: views, no copies.
    first = int(np.argmax(after))
    tw = t[first:]
    n_final = int(np.count_nonzero(tw >= tw[-1] - final_window + tol))
    settling, overshoot, error, abs_error, peak, final = _window_metrics(
        tw, z[:, first:], r[:, first:], i[:, first:], n_final, threshold
    )
    return Metrics(settling, overshoot, error, abs_error * ts, peak, final)


@njit(cache=True, nogil=True, error_model="numpy")
def _window_metrics(tw, zw, rw, iw, n_final, threshold):
    """The metrics of each run over the window (module docstring), the IAE without its
    factor ``Ts``: a tuple of (n,) arrays in :data:`METRIC_NAMES` order.

    ``tw`` (W,) holds the window's times, s; ``zw``, ``rw``, ``iw`` (n, W) the runs'
    position m, reference m and current A over it; the last ``n_final`` samples are the
    final window. Each run's sums run over its samples in time order, so a run's metrics
    do not depend on the other runs of the batch; a NaN sample propagates into the
    maxima as in NumPy.
    """
    n, w = zw.shape
    settling, overshoot, error = np.empty(n), np.empty(n), np.empty(n)
    abs_error, peak_current, final = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        zsum = 0.0
        rsum = 0.0
        for j in range(w - n_final, w):
            zsum += zw[k, j]
            rsum += rw[k, j]
        zf = zsum / n_final
        dz = zf - zw[k, 0]  # data index: the window's first sample
        band = threshold * abs(dz)
        direction = np.sign(dz)
        settled = 0  # one past the last sample outside the band
        excess = -np.inf
        iae = 0.0
        peak = -np.inf
        for j in range(w):
            off = zw[k, j] - zf
            if abs(off) >= band:
                settled = j + 1
            excess = _nan_max(excess, direction * off)
            iae += abs(rw[k, j] - zw[k, j])
            peak = _nan_max(peak, abs(iw[k, j]))
        settling[k] = tw[settled] - tw[0] if settled < w else np.inf  # data index: as above
        overshoot[k] = 100.0 * _nan_max(excess, 0.0) / abs(dz) if dz != 0.0 else 0.0
        error[k] = rsum / n_final - zf
        abs_error[k] = iae
        peak_current[k] = peak
        final[k] = zf
    return settling, overshoot, error, abs_error, peak_current, final


@njit(inline="always")
def _nan_max(a, b):
    """The larger of ``a`` and ``b``, NaN if either is (``np.maximum``'s rule)."""
    if a != a or b != b:
        return a + b
    return a if a >= b else b
