"""The safety specification of the real-time path: the limits as data, and one pure check.

:func:`limits` derives a :class:`Limits` (plain numbers) from the rig file and a few
stated :class:`SafetyOptions`. :func:`check` is a pure function of (limits, state, raw
reading, command, time since the last good sample) that returns the next state, a stop
reason (0 when the sample passes) and the command to write: the clamped command, or 0 A
on a trip. The loop (:func:`maglevkit.rt.loop.run`) calls it on every sample; the
firmware implements the same rules with the same reason names and codes, and the rules
are written down rule for rule in ``docs/realtime.md`` ("The safety specification").

The check's inputs and state are plain numbers: the reading is the A/D code (a float,
so a host driver's NaN or infinity reaches the check), counters are whole numbers, the
heat is A^2 s. Nothing is allocated per sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from maglevkit.errors import MaglevError
from maglevkit.plant import kernels
from maglevkit.validate import non_negative, positive

#: Every stop reason and its code. 0 is not a stop: the sample passed. The safety rules
#: are applied in the order of their codes (10 .. 19); the first that applies is the reason.
REASONS: dict[str, int] = {
    "ok": 0,
    "completed": 1,
    "interrupted": 2,
    "terminated": 3,
    "overrun": 10,
    "bad_reading": 11,
    "adc_rail": 12,
    "out_of_span": 13,
    "out_of_window": 14,
    "frozen": 15,
    "at_support": 16,
    "at_face": 17,
    "bad_command": 18,
    "current_budget": 19,
    "read_error": 20,
    "write_error": 21,
    "close_error": 22,
    "software_error": 23,
    "watchdog": 24,
}

#: The name of each code.
NAMES: dict[int, str] = {code: name for name, code in REASONS.items()}

#: What each stop reason means, for messages and docs.
MEANINGS: dict[str, str] = {
    "completed": "the run reached its duration",
    "interrupted": "SIGINT (Ctrl-C)",
    "terminated": "SIGTERM",
    "overrun": "the time since the last good sample exceeded the allowed gap",
    "bad_reading": "the reading was NaN, infinite or not a number",
    "adc_rail": "the reading was at the A/D converter's first or last code",
    "out_of_span": "the reading was outside the span the healthy rig can produce",
    "out_of_window": "the reading was outside the window asked for",
    "frozen": "the same A/D code was read for longer than the frozen time",
    "at_support": "the reading stayed at the support while the command would lift the magnet",
    "at_face": "the reading stayed at the coil face while the command holds the magnet there",
    "bad_command": "the controller's command was not a finite number",
    "current_budget": "the coil's I^2t budget above its continuous rating was spent",
    "read_error": "the driver's read raised an error",
    "write_error": "the driver's write raised an error",
    "close_error": "the driver's close raised an error",
    "software_error": "the controller or the loop raised an error",
    "watchdog": "the board's watchdog zeroed the output (reported by the driver)",
}

#: The false-trip probability per sample the frozen rule is allowed: it is on only when
#: healthy noise repeats one code ``frozen_samples`` times in a row less often than this
#: (at 1 kHz, about one false trip in 30 years of running).
FROZEN_FALSE_RATE = 1e-12

#: Points of the position grid on which the healthy span is found.
_SPAN_POINTS = 1001

#: Points of the current grid on which each stop's reading is fitted.
_CURRENT_POINTS = 21


class SafetyStop(Exception):  # noqa: N818 (a stop, not an error of the program)
    """Raised by a driver whose board stopped on its own, with the board's stop reason.

    Parameters
    ----------
    reason : str
        One of :data:`REASONS` (e.g. ``"watchdog"``, or a rule the firmware tripped).
    detail : str
        What the board reported.
    """

    def __init__(self, reason: str, detail: str = "") -> None:
        if reason not in REASONS or REASONS[reason] < REASONS["overrun"]:
            raise MaglevError(f"SafetyStop reason must be a stop reason code >= 10; got {reason!r}")
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason


@dataclass(frozen=True)
class SafetyOptions:
    """The stated options of the safety limits (defaults in ``docs/realtime.md``).

    Parameters
    ----------
    max_late : float
        Allowed gap between good samples, in periods beyond the one expected: a gap over
        ``(1 + max_late) Ts`` trips ``overrun``. > 0; default 10 (11 ms at 1 kHz).
    stop_time : float
        How long the reading may stay at a stop while the command exceeds the current
        that holds the magnet there, s. > 0; default 1.5.
    stop_tolerance : float
        A reading counts as "at a stop" when it is within the readings of the magnet
        ``stop_tolerance`` m from the stop, plus the noise margin. >= 0; default 0.1e-3.
    frozen_time : float
        How long one A/D code may repeat, s. > 0; default 0.05. The rule is on only on a
        rig whose noise makes such a repeat improbable (:data:`FROZEN_FALSE_RATE`).
    noise_sigmas : float
        The noise margin around every span and band, in rms noise values (plus one code
        for the rounding). > 0; default 6.
    window : (float, float) or None
        The calibrated readings allowed, m, (low, high); outside: ``out_of_window``.
        Default None: no window beyond the healthy span.
    """

    max_late: float = 10.0
    stop_time: float = 1.5
    stop_tolerance: float = 0.1e-3
    frozen_time: float = 0.05
    noise_sigmas: float = 6.0
    window: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        positive("max_late", self.max_late)
        positive("stop_time", self.stop_time)
        non_negative("stop_tolerance", self.stop_tolerance)
        positive("frozen_time", self.frozen_time)
        positive("noise_sigmas", self.noise_sigmas)
        if self.window is not None:
            lo, hi = (float(x) for x in self.window)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise MaglevError(
                    f"window must be (low, high) finite with low < high, m; got {self.window!r}"
                )
            object.__setattr__(self, "window", (lo, hi))


class Limits(NamedTuple):
    """The limits the check enforces, as plain numbers (the C struct has these fields).

    Codes are A/D codes (0 .. ``adc_top``); currents A; times s.

    Attributes
    ----------
    sample_time : float
        Ts, s.
    max_gap : float
        Largest time allowed since the last good sample, s.
    adc_clips : int
        1 when the A/D clips (its first and last codes are rails), else 0.
    adc_top : float
        The last code, ``2**bits - 1``.
    span_lo, span_hi : float
        The codes the healthy rig can produce, noise margin included (inclusive).
    window_lo, window_hi : float
        The codes of the calibrated window (the span when no window is given).
    frozen_samples : int
        Consecutive repeats of one code allowed; 0 turns the rule off.
    stop_samples : int
        The largest up/down count allowed at a stop (:func:`check`): samples at the stop
        with the command above its hold current, less those at or below it.
    support_code, support_slope, support_width : float
        The reading with the magnet at the support is ``support_code + support_slope * i``
        codes at coil current i A, within ``support_width`` codes.
    support_current : float
        The current that holds the magnet at the support, A: above it, the magnet lifts.
    face_code, face_slope, face_width, face_current : float
        The same at the coil face: above ``face_current`` the magnet is held there.
    peak_current : float
        Commands are clamped to [-peak_current, peak_current], A.
    continuous_current : float
        The continuous rating, A.
    budget : float
        The I^2t budget above the continuous rating, A^2 s.
    """

    sample_time: float
    max_gap: float
    adc_clips: int
    adc_top: float
    span_lo: float
    span_hi: float
    window_lo: float
    window_hi: float
    frozen_samples: int
    stop_samples: int
    support_code: float
    support_slope: float
    support_width: float
    support_current: float
    face_code: float
    face_slope: float
    face_width: float
    face_current: float
    peak_current: float
    continuous_current: float
    budget: float


class State(NamedTuple):
    """What the check remembers between samples (plain numbers).

    Attributes
    ----------
    last_code : float
        The previous sample's code (NaN before the first sample).
    same_run : int
        How many consecutive samples read ``last_code``.
    support_run, face_run : int
        The up/down count at the support / the face: up one on a sample at the stop with
        the command above its hold current, down one (not below 0) on a sample at the
        stop with the command at or below it, 0 on a sample away from the stop.
    heat : float
        The I^2t spent above the continuous rating, A^2 s (never below 0).
    command : float
        The command written at the previous sample, A: the coil current while this
        sample's reading was taken.
    """

    last_code: float = math.nan
    same_run: int = 0
    support_run: int = 0
    face_run: int = 0
    heat: float = 0.0
    command: float = 0.0


def initial_state() -> State:
    """The state before the first sample."""
    return State()


def check(
    limits: Limits, state: State, code: float, command: float, elapsed: float
) -> tuple[State, int, float]:
    """The safety rules of one sample (``docs/realtime.md``, rule for rule).

    Parameters
    ----------
    limits : Limits
    state : State
        The state after the previous sample (:func:`initial_state` before the first).
    code : float
        The raw reading as an A/D code (:func:`reading_code`); NaN or infinite when the
        driver returned no finite number.
    command : float
        The controller's current command for this sample, A (may be NaN).
    elapsed : float
        Time since the last sample that passed the check, s (``sample_time`` at the
        first sample).

    Returns
    -------
    (state, reason, write) : (State, int, float)
        The next state; 0 or the code of the first rule that trips (:data:`REASONS`);
        the command to write, A: 0 on a trip, else the command clamped to the peak.
    """
    if elapsed > limits.max_gap:
        return state, 10, 0.0
    if not math.isfinite(code):
        return state, 11, 0.0
    if limits.adc_clips and (code <= 0.0 or code >= limits.adc_top):
        return state, 12, 0.0
    if code < limits.span_lo or code > limits.span_hi:
        return state, 13, 0.0
    if code < limits.window_lo or code > limits.window_hi:
        return state, 14, 0.0
    same_run = state.same_run + 1 if code == state.last_code else 1
    if limits.frozen_samples > 0 and same_run > limits.frozen_samples:
        return state, 15, 0.0
    i = state.command
    support_run = _stop_run(
        state.support_run, code, i, limits.support_code, limits.support_slope,
        limits.support_width, limits.support_current,
    )
    if support_run > limits.stop_samples:
        return state, 16, 0.0
    face_run = _stop_run(
        state.face_run, code, i, limits.face_code, limits.face_slope, limits.face_width,
        limits.face_current,
    )
    if face_run > limits.stop_samples:
        return state, 17, 0.0
    if not math.isfinite(command):
        return state, 18, 0.0
    write = min(max(command, -limits.peak_current), limits.peak_current)
    heat = max(0.0, state.heat + (write * write - limits.continuous_current**2) * elapsed)
    if heat > limits.budget:
        return state, 19, 0.0
    return State(code, same_run, support_run, face_run, heat, write), 0, write


def _stop_run(run: int, code: float, i: float, at: float, slope: float, width: float,
              hold: float) -> int:
    """A stop rule's up/down count after one sample (rules 16 and 17).

    The reading ``code`` is at the stop when ``|code - (at + slope i)| <= width`` (codes,
    ``i`` the held command, A); it counts when, in addition, ``i > hold`` A. Counting adds
    one; at the stop without counting (the command dipped to the hold current or below)
    takes one back, down to 0; away from the stop the count restarts at 0.
    """
    if abs(code - (at + slope * i)) > width:
        return 0
    return run + 1 if i > hold else max(run - 1, 0)


def reading_code(sp: np.ndarray, volts: Any) -> float:
    """The A/D code of a driver's reading ``volts`` V, as the check takes it.

    ``sp`` is ``rig.sensor_params()``. A non-numeric reading gives NaN; NaN and
    infinities pass through unchanged; a finite reading is rounded and clipped as the
    rig's A/D does (:func:`maglevkit.plant.kernels.adc_code`).
    """
    try:
        v = float(volts)
    except (TypeError, ValueError, OverflowError):
        return math.nan
    if not math.isfinite(v):
        return v
    return float(kernels.adc_code(sp, v))


def limits(rig: Any, options: SafetyOptions | None = None) -> Limits:
    """The safety limits of ``rig`` under ``options`` (derivation in ``docs/realtime.md``).

    Parameters
    ----------
    rig : maglevkit.plant.Rig
        Its sensor model and A/D (the readings at each position and current), its stops,
        its force law (the hold currents), its coil rating and its sample time.
    options : SafetyOptions, optional
        Default ``SafetyOptions()``.

    Returns
    -------
    Limits

    Raises
    ------
    MaglevError
        When the rig's model gives no finite reading or no finite limit (an absurd rig: a
        subnormal magnet, a peak current of 1e308 A), or the window holds no reading the
        healthy rig can produce, or it is not one range of codes.
    """
    opts = SafetyOptions() if options is None else options
    try:
        with np.errstate(all="ignore"):
            lim = _limits(rig, opts)
    except ArithmeticError as exc:
        raise MaglevError(f"the rig's model gives no safety limits ({exc})") from None
    bad = [name for name, value in lim._asdict().items() if not math.isfinite(value)]
    if bad:
        raise MaglevError(f"the rig's model gives non-finite safety limits: {', '.join(bad)}")
    return lim


def _limits(rig: Any, opts: SafetyOptions) -> Limits:
    """:func:`limits`, before its checks."""
    sp = rig.sensor_params()
    ts = float(rig.sample_time)
    levels = float(sp[kernels.SP.adc_levels])
    step = (sp[kernels.SP.adc_hi] - sp[kernels.SP.adc_lo]) / levels
    clips = bool(rig.adc.quantize)
    sigma = float(rig.sensor.noise_std) / step  # noise, codes rms
    margin = float(opts.noise_sigmas * sigma + 1.0)
    z_lo, z_hi = float(rig.stops.z_min), float(rig.stops.z_max)
    coil = rig.coil
    currents = np.linspace(*_current_range(rig), _CURRENT_POINTS)

    def codes(z: Any, i: Any) -> np.ndarray:
        """Unrounded A/D codes of the noise-free reading at z m, i A."""
        v = np.asarray(rig.sensor_voltage(z, i), dtype=float)
        return (v - sp[kernels.SP.adc_lo]) / step

    grid = np.linspace(z_lo, z_hi, _SPAN_POINTS)
    span = codes(grid[:, None], currents[None, :])
    if not np.all(np.isfinite(span)):
        raise MaglevError("the rig's sensor model gives a non-finite reading within the stops")
    span_lo, span_hi = float(np.min(span)) - margin, float(np.max(span)) + margin
    if clips:
        span_lo, span_hi = max(span_lo, 0.0), min(span_hi, levels - 1.0)
    window_lo, window_hi = (
        (span_lo, span_hi)
        if opts.window is None
        else _window_codes(sp, step, opts.window, clips, (span_lo, span_hi))
    )
    tol = float(opts.stop_tolerance)
    support = _band(codes, z_lo, min(z_lo + tol, z_hi), currents, margin)
    face = _band(codes, z_hi, max(z_hi - tol, z_lo), currents, margin)
    frozen = max(1, round(opts.frozen_time / ts))
    return Limits(
        sample_time=ts,
        max_gap=(1.0 + opts.max_late) * ts,
        adc_clips=int(clips),
        adc_top=levels - 1.0,
        span_lo=span_lo,
        span_hi=span_hi,
        window_lo=max(window_lo, span_lo),
        window_hi=min(window_hi, span_hi),
        frozen_samples=frozen if _repeat_probability(sigma, clips) ** frozen < FROZEN_FALSE_RATE
        else 0,
        stop_samples=max(1, round(opts.stop_time / ts)),
        support_code=support[0],
        support_slope=support[1],
        support_width=support[2],
        support_current=float(rig.equilibrium_current(z_lo)),
        face_code=face[0],
        face_slope=face[1],
        face_width=face[2],
        face_current=float(rig.equilibrium_current(z_hi)),
        peak_current=float(coil.peak_current),
        continuous_current=float(coil.continuous_current),
        budget=float(coil.i2t_budget),
    )


def _current_range(rig: Any) -> tuple[float, float]:
    """The coil currents the rig can carry, A: down to the amplifier's lowest output (or
    minus the peak), up to the peak rating."""
    peak = float(rig.coil.peak_current)
    low = rig.current_range[0]
    return max(-peak, min(low, peak)), peak


def _band(codes: Any, z_stop: float, z_near: float, currents: np.ndarray,
          margin: float) -> tuple[float, float, float]:
    """(code at 0 A, codes per A, half-width) of the readings from ``z_near`` to ``z_stop``.

    The line is the least-squares fit of the reading at the stop against the current; the
    half-width covers every reading between ``z_near`` and the stop at every current of
    ``currents``, plus ``margin`` codes.
    """
    at_stop = codes(z_stop, currents)
    slope, intercept = np.polynomial.polynomial.polyfit(currents, at_stop, 1)[::-1]
    near = np.stack([at_stop, codes(z_near, currents)])
    width = float(np.max(np.abs(near - (intercept + slope * currents)))) + margin
    return float(intercept), float(slope), width


def _repeat_probability(sigma: float, clips: bool) -> float:
    """The largest chance that a noisy reading falls on a given code: the central code's
    probability ``erf(1 / (2 sqrt(2) sigma))`` (sigma in codes); 0 for an unrounded A/D
    with noise, 1 without noise."""
    if sigma <= 0.0:
        return 1.0
    if not clips:
        return 0.0
    return math.erf(0.5 / (math.sqrt(2.0) * sigma))


def _window_codes(sp: np.ndarray, step: float, window: tuple[float, float], clips: bool,
                  span: tuple[float, float]) -> tuple[float, float]:
    """The range of A/D codes within ``span`` whose calibrated position lies in ``window`` m.

    The calibration is a polynomial in the A/D voltage ``lo + code * step``; its roots at
    the window's ends split the span into ranges of codes, and exactly one range must lie
    inside the window (a calibration monotonic over the window).
    """
    cal = np.polynomial.Polynomial(sp[kernels.SENSOR.span("cal0", "cal3")])
    in_codes = cal(np.polynomial.Polynomial([float(sp[kernels.SP.adc_lo]), step]))
    cuts = list(span)
    for w in window:
        for root in (in_codes - w).roots():
            if abs(root.imag) <= 1e-9 * max(1.0, abs(root.real)) and span[0] < root.real < span[1]:
                cuts.append(float(root.real))
    cuts = sorted(cuts)
    inside = [
        (a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True)
        if b > a and window[0] <= in_codes((a + b) / 2) <= window[1]
    ]
    if not inside:
        raise MaglevError(
            f"window {window[0] * 1e3:g}:{window[1] * 1e3:g} mm holds none of the readings "
            "the rig can produce"
        )
    merged_lo, merged_hi = inside[0]
    for a, b in inside[1:]:
        if a > merged_hi:
            raise MaglevError(
                "window: the calibration is not monotonic over the A/D span, so the window "
                "is not one range of codes"
            )
        merged_hi = b
    if clips:
        return float(math.ceil(merged_lo - 1e-9)), float(math.floor(merged_hi + 1e-9))
    return merged_lo, merged_hi

