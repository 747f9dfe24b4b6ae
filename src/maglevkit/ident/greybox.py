"""Grey-box identification: fit rig parameters to a logged run, with standard errors.

The model is the rig itself. Its parameters named by ``keys`` (dotted rig paths, e.g.
``force.k``, ``coil.inductance``) are free; the rest stay those of the starting rig. The
log is cut into segments of equal length (:func:`segments`); each is replayed open loop
from its own initial state by :func:`maglevkit.sim.replay.replay` with the logged
commands, and :func:`scipy.optimize.least_squares` (Levenberg-Marquardt) minimizes the sum
of squared differences between the logged and the predicted readings over the parameters and every
segment's initial state (multiple shooting: the open-loop plant is unstable, so one long
replay would diverge from the log). The segments' states are nuisance parameters; the
Jacobian's block structure (each segment depends on its own state only) makes a
forward-difference Jacobian cost ``len(keys) + 3`` replays whatever the number of segments.

The software of the run stays the starting rig's: the logged readings went through its
calibration and the logged commands through its volts per ampere, so the candidate rig's
sensor is read through the starting rig's calibration and driven through its conversion
(:meth:`maglevkit.plant.Rig.sensor_params` and ``actuator_params`` with ``nominal``).

Standard errors come from the Jacobian at the solution, ``cov = s^2 (J^T J)^-1`` with
``s^2`` the residual variance (sum of squares over samples minus parameters), the usual
linearized least-squares covariance: valid when the residuals are the sensor's white
noise, which they are at the true parameters because the commands are known exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from maglevkit.errors import MaglevError
from maglevkit.ident.logs import Log, on_grid
from maglevkit.plant import kernels
from maglevkit.plant.params import active_leaves, leaves
from maglevkit.sim.replay import replay
from maglevkit.validate import integer, positive

#: Rig keys a log cannot inform: the run's timing and design, the software's calibration,
#: the converters (piecewise constant), the stops (a clamp).
NOT_FITTED = ("sample_time", "delay_samples", "control_start", "design_z0")
NOT_FITTED_GROUPS = ("sensor.calibration.", "adc.", "dac.", "stops.")

#: Readings within this distance of the reading at a stop are left out, m: the replay of a
#: magnet resting on a stop does not depend on its state.
STOP_MARGIN = 0.1e-3

#: How far outside the sensor's calibrated span a reading is still taken for a position,
#: in spans: farther out the calibration is an extrapolation (the MagnetoShield's cubic of
#: its power-law Hall curve reads -0.4 mm for a magnet 0.19 mm off the ground).
CALIBRATION_SLACK = 0.25

#: Steps of the segments' initial states in the solver's variables: m, m/s, A.
_STATE_SCALE = np.array([1e-3, 1e-2, 1e-2])

#: The forward-difference step, relative to a variable of size 1 (sqrt of the float eps).
_STEP = float(np.sqrt(np.finfo(float).eps))


@dataclass(frozen=True)
class Fit:
    """The result of :func:`fit_log`.

    Attributes
    ----------
    keys : tuple of str
        The fitted rig parameters (dotted paths).
    start, value, stderr : ndarray (P,)
        Their starting values, fitted values and standard errors, SI units.
    correlation : ndarray (P, P)
        Correlation matrix of the fitted values.
    rig : Rig
        The starting rig with the fitted values.
    residual_rms : float
        Root-mean-square reading residual at the solution, m.
    samples, segments : int
        Readings used, and the segments they were cut into.
    segment_time : float
        Length of a segment, s.
    """

    keys: tuple[str, ...]
    start: np.ndarray
    value: np.ndarray
    stderr: np.ndarray
    correlation: np.ndarray
    rig: Any
    residual_rms: float
    samples: int
    segments: int
    segment_time: float

    def units(self) -> tuple[str, ...]:
        """Each key's unit, as the rig declares it."""
        fields = dict(leaves(type(self.rig)))
        return tuple(fields[k].metadata["unit"] for k in self.keys)

    def strongly_correlated(self, limit: float = 0.95) -> list[tuple[str, str, float]]:
        """Pairs of keys whose fitted values correlate beyond ``limit`` in magnitude."""
        out = []
        for a in range(len(self.keys)):
            for b in range(a + 1, len(self.keys)):
                r = float(self.correlation[a, b])
                if abs(r) > limit:
                    out.append((self.keys[a], self.keys[b], r))
        return out


class Reparam:
    """The solver's variables ``x`` (P,) for rig parameters ``keys`` starting at ``start``:
    a positive parameter is fitted as the log of its ratio to its start (it stays positive
    without bounds), any other as its change in units of its start (or of 1e-3)."""

    def __init__(self, rig: Any, keys: tuple[str, ...], start: np.ndarray) -> None:
        fields = dict(leaves(type(rig)))
        self.base, self.keys, self.start = rig, keys, start
        self.logarithmic = np.array([fields[k].metadata["rule"][0] == "positive" for k in keys])
        self.scale = np.where(start != 0.0, np.abs(start), 1e-3)

    def values(self, x: np.ndarray) -> np.ndarray:
        """The parameters' values, SI."""
        return np.where(self.logarithmic, self.start * np.exp(x), self.start + self.scale * x)

    def rig(self, x: np.ndarray) -> Any:
        """The starting rig with the values of ``x`` (``MaglevError`` if it refuses them)."""
        return self.base.with_(**dict(zip(self.keys, self.values(x).tolist(), strict=True)))

    def values_and_errors(self, x: np.ndarray, cov_x: np.ndarray, full: bool = False):
        """``(values, stderr)`` (and their covariance with ``full``) from the covariance of
        ``x`` (P, P), by the delta method."""
        value = self.values(x)
        slope = np.where(self.logarithmic, value, self.scale)  # d value / d x
        cov = cov_x * np.outer(slope, slope)
        stderr = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        return (value, stderr, cov) if full else (value, stderr)


def check_keys(rig: Any, keys: tuple[str, ...]) -> np.ndarray:
    """The starting values of ``keys`` in ``rig``; each must be a number the log can inform.

    Raises
    ------
    MaglevError
        For an empty list, a repeated key, a path that is not a rig parameter, one that
        belongs to another choice of this rig, one that is not a real number, or one of
        :data:`NOT_FITTED` and :data:`NOT_FITTED_GROUPS`.
    """
    if not keys:
        raise MaglevError(
            "--fit must name at least one rig parameter, e.g. force.C,coil.inductance"
        )
    if len(set(keys)) != len(keys):
        raise MaglevError(f"--fit must name each parameter once; got {','.join(keys)}")
    present = {path: (f, v) for path, f, v in active_leaves(rig)}
    every = dict(leaves(type(rig)))
    starts = []
    for key in keys:
        if key not in every:
            raise MaglevError(f"--fit: {key} is not a rig parameter (maglev rig lists them)")
        if key not in present:
            raise MaglevError(f"--fit: {key} does not belong to this rig's choices (its law, "
                              "sensor kind or amplifier mode)")
        f, value = present[key]
        if key in NOT_FITTED or key.startswith(NOT_FITTED_GROUPS):
            raise MaglevError(f"--fit: {key} is fixed by the run, not by the physics; "
                              "it cannot be fitted from a log")
        if f.metadata["rule"][0] not in ("positive", "non_negative", "finite", "range"):
            raise MaglevError(f"--fit: {key} is not a real number; it cannot be fitted")
        starts.append(float(value))
    return np.array(starts)


def at_rails(rig: Any, reading: np.ndarray, command: np.ndarray) -> np.ndarray:
    """Which readings (T,) m came from an A/D code at a rail, (T,) bool: the first or last
    code, whose reading is clipped and so no longer follows the magnet (the replay, which
    has no A/D, would predict the unclipped one).

    A rail's reading is the rig's calibration of the rail code's voltage with the command
    before it (``command[k - 1]``, A: the feedthrough compensation's, 0 at the first
    sample); a reading counts as at the rail when it is nearer to that than to the next
    code's, or beyond it. None for an A/D that does not clip (``adc.quantize = false``).
    """
    sp = rig.sensor_params()
    if not rig.adc.quantize:
        return np.zeros(reading.shape, dtype=bool)
    lo, hi = float(sp[kernels.SP.adc_lo]), float(sp[kernels.SP.adc_hi])
    step = (hi - lo) / float(sp[kernels.SP.adc_levels])
    top = hi - step
    u = np.concatenate([[0.0], np.asarray(command, dtype=float)[:-1]])
    out = np.zeros(reading.shape, dtype=bool)
    for rail, inner in ((lo, lo + step), (top, top - step)):
        y_rail = np.array([kernels.calibrate(sp, rail, x) for x in u])
        y_inner = np.array([kernels.calibrate(sp, inner, x) for x in u])
        mid = (y_rail + y_inner) / 2.0
        with np.errstate(invalid="ignore"):
            out |= np.where(y_rail < y_inner, reading <= mid, reading >= mid)
    return out


def segments(rig: Any, reading: np.ndarray, present: np.ndarray, length: int,
             first: int, last: int, command: np.ndarray | None = None) -> np.ndarray:
    """First samples of consecutive segments of ``length`` usable samples in [first, last).

    A sample is usable when the log holds it and its reading lies between the readings of
    the magnet :data:`STOP_MARGIN` inside the stops (the rig's noise-free sensor chain at
    ``stops.z_min + STOP_MARGIN`` and ``stops.z_max - STOP_MARGIN``), and within
    :data:`CALIBRATION_SLACK` of the sensor's calibrated span. Given the logged
    ``command`` (T,) A, those readings are taken at each sample's coil current, between
    the two commands before it (the feedthrough and its compensation move a resting
    magnet's reading with the current), and a reading at an A/D rail (:func:`at_rails`)
    is not usable either; without it, at no current.
    """
    if command is None:
        currents = np.zeros((1, reading.size))
        prev = currents[0]
    else:
        u = np.asarray(command, dtype=float)
        prev = np.concatenate([[0.0], u[:-1]])
        currents = np.stack([prev, np.concatenate([[0.0, 0.0], u[:-2]])])
    near = (rig.stops.z_min + STOP_MARGIN, rig.stops.z_max - STOP_MARGIN)
    lo_at, hi_at = (np.stack([np.asarray(rig.measure(z, i, 0.0, prev), dtype=float)
                              * np.ones(reading.size) for i in currents]) for z in near)
    lo, hi = np.max(lo_at, axis=0), np.min(hi_at, axis=0)
    cal = rig.sensor.calibration
    if rig.sensor.kind != "ideal":
        slack = CALIBRATION_SLACK * (cal.z_max - cal.z_min)
        lo, hi = np.maximum(lo, cal.z_min - slack), np.minimum(hi, cal.z_max + slack)
    with np.errstate(invalid="ignore"):
        ok = present & (reading > np.minimum(lo, hi)) & (reading < np.maximum(lo, hi))
    if command is not None:
        ok &= ~at_rails(rig, reading, command)
    starts = []
    k = first
    while k + length <= last:
        bad = np.flatnonzero(~ok[k : k + length])
        if bad.size:
            k += int(bad[-1]) + 1
        else:
            starts.append(k)
            k += length
    return np.array(starts, dtype=np.int64)


def _initial_states(reading: np.ndarray, command: np.ndarray, starts: np.ndarray,
                    ts: float, delay: int, stops: tuple[float, float]) -> np.ndarray:
    """A first guess of each segment's state: position and velocity from its first readings
    (a straight line through five), current the command before it (its steady value).
    The position is kept between the ``stops`` (m): a reading outside the calibrated span
    may lie beyond one, and a replay started there rests on the stop, where its readings
    do not depend on the state the fit adjusts."""
    x0 = np.empty((starts.size, 3))
    t = np.arange(5) * ts
    for s, k in enumerate(starts):
        slope, offset = np.polyfit(t, reading[k : k + 5], 1)
        x0[s] = min(max(offset, stops[0]), stops[1]), slope, command[k - 1 - delay]
    return x0


def fit_log(
    log: Log,
    rig: Any,
    keys: tuple[str, ...] | list[str],
    *,
    segment: float = 0.05,
    start: float | None = None,
    stop: float | None = None,
    substeps: int = 4,
    staged: bool = True,
) -> Fit:
    """Fit the rig parameters ``keys`` to ``log`` (module docstring).

    Parameters
    ----------
    log : Log
        Made at ``rig.sample_time`` (:func:`maglevkit.ident.logs.load_log`).
    rig : Rig
        The starting point, and the rig the run was made with (its calibration and its
        command conversion are the run's software).
    keys : sequence of str
        Dotted paths of the parameters to fit (:func:`check_keys`).
    segment : float
        Length of each replayed segment, s (> 0); at least 5 samples.
    start, stop : float, optional
        The part of the log to use, s from its first sample; default from the rig's
        control start to the end.
    substeps : int
        RK4 steps per sample in the replay.
    staged : bool
        With several keys, first fit each alone, in order, each from the one before,
        then all from there (default); False: all at once from ``rig``.

    Returns
    -------
    Fit

    Raises
    ------
    MaglevError
        For a bad key or option, a log too short for one segment, a key that does not
        change the predicted readings, or a fit that does not converge.
    """
    keys = tuple(keys)
    start_values = check_keys(rig, keys)
    if staged and len(keys) > 1:
        # A staged start: each key alone, in the order given, from the one before; then
        # all together. Started jointly from a force constant 6 % off, the MagnetoShield's
        # inductance ran to a quarter or to 1.3 times its value with a small error.
        staged = rig
        for key in keys:
            staged = fit_log(log, staged, [key], segment=segment, start=start, stop=stop,
                             substeps=substeps).rig
        joint = fit_log(log, staged, keys, segment=segment, start=start, stop=stop,
                        substeps=substeps, staged=False)
        return replace(joint, start=start_values)
    ts = float(rig.sample_time)
    length = int(round(positive("--segment", segment) / ts))
    if length < 5:
        raise MaglevError(
            f"--segment must span at least 5 samples ({5 * ts:g} s); got {segment:g} s"
        )
    substeps = integer("substeps", substeps, minimum=1)
    delay = int(rig.delay_samples)
    reading, command, present = on_grid(log, ts)
    first = int(round((rig.control_start if start is None else start) / ts))
    last = reading.size if stop is None else min(reading.size, int(round(stop / ts)))
    starts = segments(rig, reading, present, length, max(first, delay + 1), last, command)
    if starts.size == 0:
        raise MaglevError(
            f"the log has no stretch of {length} samples ({length * ts:g} s) with the magnet "
            "off both stops in the part used; record a longer levitating run or shorten --segment"
        )
    observed = np.stack([reading[k : k + length] for k in starts])
    current_mode = rig.amplifier.sets_current
    n_state = 2 if current_mode else 3
    z_lo, z_hi = float(rig.stops.z_min), float(rig.stops.z_max)
    x0_guess = _initial_states(reading, command, starts, ts, delay, (z_lo, z_hi))
    reparam = Reparam(rig, keys, start_values)
    n_keys = len(keys)
    u = np.ascontiguousarray(command)

    def states(x: np.ndarray) -> np.ndarray:
        x0 = x0_guess.copy()
        x0[:, :n_state] += x[n_keys:].reshape(-1, n_state) * _STATE_SCALE[:n_state]
        return x0

    def candidate(x: np.ndarray) -> Any:
        return reparam.rig(x[:n_keys])

    # The sensor and actuator vectors change only with their own keys: keep them otherwise.
    sensing = any(k.startswith(("sensor.", "magnet.")) for k in keys)
    driving = any(k.startswith("amplifier.") for k in keys)
    fixed_sp = np.ascontiguousarray(rig.sensor_params(rig))
    fixed_ap = np.ascontiguousarray(rig.actuator_params(rig))

    def predict(x: np.ndarray) -> np.ndarray | None:
        try:
            cand = candidate(x)
        except MaglevError:
            return None
        sp = np.ascontiguousarray(cand.sensor_params(rig)) if sensing else fixed_sp
        ap = np.ascontiguousarray(cand.actuator_params(rig)) if driving else fixed_ap
        pp = np.ascontiguousarray(cand.plant_params())
        return replay(sp, ap, pp, current_mode, z_lo, z_hi, ts, substeps, delay, u, starts,
                      length, states(x))

    def residuals(x: np.ndarray) -> np.ndarray:
        y = predict(x)
        if y is None or not np.all(np.isfinite(y)):
            return np.full(observed.size, 1.0)  # a rig that cannot be built, or diverges
        return (y - observed).ravel()

    x_init = np.zeros(n_keys + n_state * starts.size)
    base = residuals(x_init)
    # The solver's stopping tests are absolute: residuals of a few micrometres would stop
    # it at once. In units of the starting residual's rms they are of order one.
    unit = max(float(np.sqrt(np.mean(base**2))), 1e-12)
    for k, key in enumerate(keys):
        probe = x_init.copy()
        probe[k] = 1e-3
        if np.max(np.abs(residuals(probe) - base)) == 0.0:
            raise MaglevError(f"--fit: {key} does not change the readings this log predicts; "
                              "it cannot be fitted from it")
    n_seg = starts.size

    def jacobian(x: np.ndarray) -> np.ndarray:
        """Forward differences in ``len(keys) + n_state`` replays: each segment's residuals
        depend on the parameters and on its own state only, so one replay perturbs the same
        state component of every segment at once."""
        r0 = residuals(x) / unit
        jac = np.zeros((r0.size, x.size))
        for k in range(n_keys):
            step = _STEP * max(1.0, abs(x[k]))
            probe = x.copy()
            probe[k] += step
            jac[:, k] = (residuals(probe) / unit - r0) / step
        rows = np.arange(r0.size).reshape(n_seg, length)
        for c in range(n_state):
            cols = n_keys + np.arange(n_seg) * n_state + c
            steps = _STEP * np.maximum(1.0, np.abs(x[cols]))
            probe = x.copy()
            probe[cols] += steps
            diff = (residuals(probe) / unit - r0).reshape(n_seg, length) / steps[:, None]
            jac[rows, cols[:, None]] = diff
        return jac

    result = least_squares(lambda x: residuals(x) / unit, x_init, jac=jacobian,
                           x_scale="jac", method="lm")
    if not result.success:
        raise MaglevError(f"the fit did not converge: {result.message}")
    r = result.fun * unit
    dof = r.size - result.x.size
    if dof <= 0:
        raise MaglevError("the log holds fewer readings than there are unknowns; use a longer log")
    jac = unit * result.jac
    s2 = float(r @ r) / dof
    cov_x = s2 * np.linalg.pinv(jac.T @ jac)
    value, stderr, cov = reparam.values_and_errors(result.x[:n_keys],
                                                   cov_x[:n_keys, :n_keys], full=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(stderr, stderr)
    return Fit(
        keys=keys,
        start=start_values,
        value=value,
        stderr=stderr,
        correlation=np.nan_to_num(corr, nan=0.0),
        rig=candidate(result.x),
        residual_rms=math.sqrt(float(r @ r) / r.size),
        samples=int(r.size),
        segments=int(starts.size),
        segment_time=length * ts,
    )
