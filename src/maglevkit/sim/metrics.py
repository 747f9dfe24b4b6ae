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


#: The rows of the running sums (:func:`add_sample`): the IAE without its factor ``Ts``,
#: the peak ``|i|``, the sum of ``r`` over the final part.
IAE, PEAK, REF_SUM = range(3)

#: Default settling band, a fraction of the step size.
THRESHOLD = 0.02
#: Default length of the final window whose means give the final values, s.
FINAL_WINDOW = 0.2


def metric_window(t: np.ndarray, start: float, final_window: float = FINAL_WINDOW) -> tuple:
    """The metrics' window on the uniform grid ``t`` (T,) s: ``(first, n_final, ts)``, its
    first sample (``t >= start``), the samples of its final part and the grid's step, s."""
    final_window = positive("final_window", final_window)
    ts = t[1] - t[0] if t.size > 1 else 1.0
    tol = 1e-9 * ts
    after = t >= start - tol
    if not after.any():
        raise MaglevError(f"start must leave at least one sample; got {start!r} s")
    # The window and its final part are tails of the grid.
    first = int(np.argmax(after))
    tw = t[first:]
    n_final = int(np.count_nonzero(tw >= tw[-1] - final_window + tol))
    return first, n_final, float(ts)


def step_metrics(
    t: np.ndarray,
    z: np.ndarray,
    r: np.ndarray,
    i: np.ndarray,
    *,
    start: float,
    threshold: float = THRESHOLD,
    final_window: float = FINAL_WINDOW,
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
    t = np.asarray(t, dtype=float)
    z, r, i = np.broadcast_arrays(*(np.atleast_2d(np.asarray(a, dtype=float)) for a in (z, r, i)))
    first, n_final, ts = metric_window(t, start, final_window)
    sums = window_sums(z[:, first:], r[:, first:], i[:, first:], z.shape[1] - first - n_final)
    return window_metrics(t[first:], z[:, first:].T, sums, n_final, ts, threshold)


def window_metrics(
    tw: np.ndarray,
    zw: np.ndarray,
    sums: np.ndarray,
    n_final: int,
    ts: float,
    threshold: float = THRESHOLD,
) -> Metrics:
    """The metrics from the positions over the window and its running sums.

    ``tw`` (W,) holds the window's times, s; ``zw`` (W, n) the runs' positions over it, m
    (sample-major, as the simulator records them);
    ``sums`` (3, n) the running sums of :func:`add_sample` over it (the simulator adds each
    sample as it goes); the last ``n_final`` samples are the final part.
    """
    settling, overshoot, error, final = _position_metrics(
        tw, zw, sums[REF_SUM], n_final, threshold
    )
    return Metrics(settling, overshoot, error, sums[IAE] * ts, sums[PEAK], final)


def new_sums(n: int) -> np.ndarray:
    """Running sums of n runs before their first sample, (3, n): see :func:`add_sample`."""
    sums = np.zeros((3, n))
    sums[PEAK] = -np.inf
    return sums


@njit(inline="always")
def add_sample(sums, k, z, r, i, final):
    """Add one window sample of run k (position ``z`` m, reference ``r`` m, current ``i`` A)
    to its running sums ``sums`` (3, n): the IAE without its factor ``Ts``, the peak
    ``|i|`` (a NaN propagates, as in NumPy) and, if ``final``, the sum of ``r`` over the
    final part. The samples must come in time order (the sums' last bits depend on it)."""
    sums[IAE, k] += abs(r - z)
    sums[PEAK, k] = _nan_max(sums[PEAK, k], abs(i))
    if final:
        sums[REF_SUM, k] += r


@njit(cache=True, nogil=True, error_model="numpy")
def window_sums(zw, rw, iw, final_from):
    """The running sums (3, n) of :func:`add_sample` over the window's samples ``zw``,
    ``rw``, ``iw`` (n, W) of each run, in time order; the final part starts at window
    sample ``final_from``."""
    n, w = zw.shape
    sums = np.zeros((3, n))
    for k in range(n):
        sums[PEAK, k] = -np.inf
        for j in range(w):
            add_sample(sums, k, zw[k, j], rw[k, j], iw[k, j], j >= final_from)
    return sums


@njit(cache=True, nogil=True, error_model="numpy")
def _position_metrics(tw, zw, rsum, n_final, threshold):
    """Settling time, overshoot, steady-state error and final value of each run (module
    docstring), (n,) arrays, from its positions ``zw`` (W, n) m over the window ``tw`` (W,)
    s and the sum ``rsum`` (n,) m of its reference over the final ``n_final`` samples.

    Each run's sums run over its samples in time order (the passes go sample by sample,
    the runs innermost), so a run's metrics do not depend on the other runs of the batch;
    a NaN sample propagates into the maxima as in NumPy.
    """
    w, n = zw.shape
    zf = np.zeros(n)
    for j in range(w - n_final, w):
        for k in range(n):
            zf[k] += zw[j, k]
    settled = np.zeros(n, dtype=np.int64)  # one past the last sample outside the band
    excess = np.full(n, -np.inf)
    band, direction = np.empty(n), np.empty(n)
    for k in range(n):
        zf[k] /= n_final
        dz = zf[k] - zw[0, k]  # data index: the window's first sample
        band[k] = threshold * abs(dz)
        direction[k] = np.sign(dz)
    for j in range(w):
        for k in range(n):
            off = zw[j, k] - zf[k]
            if abs(off) >= band[k]:
                settled[k] = j + 1
            excess[k] = _nan_max(excess[k], direction[k] * off)
    settling, overshoot, error = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        dz = zf[k] - zw[0, k]
        settling[k] = tw[settled[k]] - tw[0] if settled[k] < w else np.inf  # data index
        overshoot[k] = 100.0 * _nan_max(excess[k], 0.0) / abs(dz) if dz != 0.0 else 0.0
        error[k] = rsum[k] / n_final - zf[k]
    return settling, overshoot, error, zf


@njit(inline="always")
def _nan_max(a, b):
    """The larger of ``a`` and ``b``, NaN if either is (``np.maximum``'s rule)."""
    if a != a or b != b:
        return a + b
    return a if a >= b else b
