"""The stop rules of :func:`maglevkit.rt.safety.check` as integer thresholds for the board.

A reading is at a stop when ``|code - (at + slope i)| <= width``, and counts there when
also ``i > hold`` (``i`` the command written at the previous sample); the rule's up/down
count goes up one when it counts, down one when it is at the stop without counting, and
to 0 when it is not at the stop. For one A/D code each of these holds for one range of
commands, the counting range the top of the other, and the board holds its limits and
commands in float, so each is one range of float bit patterns (:func:`order_key`,
``fs_order_key`` in ``firmware/core/safety.c``). :func:`stop_bands` finds both for every
code a command within ``+-peak_current`` can put at the stop, by bisection on
:func:`maglevkit.rt.safety.check` itself with the limits as the board has them
(:func:`board_limits`); ``fs_check`` then takes the stop rules with integer comparisons,
exactly as ``check`` takes them.
"""

from __future__ import annotations

import math
import struct

import numpy as np

from maglevkit.rt import safety

#: The stops, in the order of their rules.
STOPS = ("support", "face")

#: The largest A/D code the board's ``uint16_t`` holds.
CODE_MAX = 2**16 - 1

#: The band of a code that is never at the stop.
_NEVER = (1, 1, 0)


def board_limits(lim: safety.Limits) -> safety.Limits:
    """``lim`` as ``fs_limits`` holds it: every float field rounded to float."""
    return lim._replace(**{
        name: float(np.float32(value)) for name, value in lim._asdict().items()
        if isinstance(value, float)
    })


def order_key(x: float) -> int:
    """The int32 of a float's bits that orders as the float does (``fs_order_key``)."""
    (bits,) = struct.unpack("<i", struct.pack("<f", x))
    return bits ^ 0x7FFFFFFF if bits < 0 else bits


def key_float(key: int) -> float:
    """The float whose :func:`order_key` is ``key``."""
    bits = key ^ 0x7FFFFFFF if key < 0 else key
    return struct.unpack("<f", struct.pack("<i", bits))[0]


#: The up/down count the probes start from: :func:`_stop_step` reads what a sample did
#: to it (3: counted, 1: at the stop below the counting range, 0: not at the stop).
_PROBE_RUN = 2


def _stop_step(lim: safety.Limits, stop: str, code: int, key: int) -> int:
    """What ``check`` does to ``stop``'s count from :data:`_PROBE_RUN` on the reading
    ``code`` with the command of key ``key`` held: the count after the sample."""
    probe = lim._replace(stop_samples=CODE_MAX)  # the probe's count never trips
    state = safety.State(support_run=_PROBE_RUN, face_run=_PROBE_RUN, command=key_float(key))
    after, reason, _ = safety.check(probe, state, float(code), 0.0, lim.sample_time)
    assert reason == 0, (code, key, reason)  # a passing code
    return getattr(after, f"{stop}_run")


def _edge(inside, key_in: int, key_out: int) -> int:
    """The last key from ``key_in`` (inside) towards ``key_out`` for which ``inside``
    holds, by bisection (``inside`` holds on one run of keys)."""
    if inside(key_out):
        return key_out
    while abs(key_out - key_in) > 1:
        mid = (key_in + key_out) // 2
        if inside(mid):
            key_in = mid
        else:
            key_out = mid
    return key_in


def _band(lim: safety.Limits, stop: str, code: int) -> tuple[int, int, int] | None:
    """The keys ``(at_lo, count_lo, hi)`` of the commands within ``+-peak_current``
    with which ``code`` is at ``stop`` (``at_lo .. hi``) and counts there
    (``count_lo .. hi``; ``count_lo > hi``: never), or None when it is never at it."""
    peak = lim.peak_current
    lo, hi = order_key(-peak), order_key(peak)
    at, slope = getattr(lim, f"{stop}_code"), getattr(lim, f"{stop}_slope")
    hold = getattr(lim, f"{stop}_current")
    centre = (code - at) / slope if slope else 0.0
    # The band's middle when it lies within the range; else it reaches the range's end,
    # or just above the hold current.
    tries = [float(np.float32(min(max(centre, -peak), peak))), peak, -peak,
             key_float(order_key(hold) + 1)]
    keys = [order_key(i) for i in tries if -peak <= i <= peak]

    def at_stop(k: int) -> bool:
        return _stop_step(lim, stop, code, k) != 0

    def counts(k: int) -> bool:
        return _stop_step(lim, stop, code, k) == _PROBE_RUN + 1

    inside = next((k for k in keys if at_stop(k)), None)
    if inside is None:
        return None
    at_lo, at_hi = _edge(at_stop, inside, lo), _edge(at_stop, inside, hi)
    count_lo = _edge(counts, at_hi, at_lo) if counts(at_hi) else at_hi + 1
    return at_lo, count_lo, at_hi


def pass_range(lim: safety.Limits) -> tuple[int, int]:
    """The first and last whole code that passes the rail, span and window rules of the
    board's limits ``lim`` (``fs_init``'s pass_lo, pass_hi)."""
    lo = math.ceil(max(lim.span_lo, lim.window_lo, 1.0 if lim.adc_clips else 0.0))
    top = math.ceil(lim.adc_top) - 1 if lim.adc_clips else CODE_MAX
    hi = math.floor(min(lim.span_hi, lim.window_hi, CODE_MAX))
    return max(lo, 0), min(hi, top)


def stop_bands(lim: safety.Limits, stop: str) -> tuple[int, list[tuple[int, int, int]]]:
    """``(first, bands)``: for the codes ``first, first + 1, ...`` that pass the rail, span
    and window rules, the command keys ``(at_lo, count_lo, hi)`` with which each is at
    ``stop`` (``at_lo .. hi``) and counts there (``count_lo .. hi``), ``at_lo > hi``: never
    at it, under the board's limits ``lim`` (:func:`board_limits`); every other code is
    at ``stop`` with no command within ``+-peak_current``. Empty: none is."""
    first, last = pass_range(lim)
    at, slope = getattr(lim, f"{stop}_code"), getattr(lim, f"{stop}_slope")
    reach = abs(slope) * lim.peak_current + getattr(lim, f"{stop}_width") + 2.0
    codes = range(max(first, math.floor(at - reach)), min(last, math.ceil(at + reach)) + 1)
    found = {c: b for c in codes if (b := _band(lim, stop, c)) is not None}
    if not found:
        return 0, []
    lo, hi = min(found), max(found)
    return lo, [found.get(c, _NEVER) for c in range(lo, hi + 1)]


def header_lines(lim: safety.Limits) -> list[str]:
    """The ``maglev_rig.h`` lines of both stops' bands: ``MR_<STOP>_FIRST``,
    ``MR_<STOP>_CODES`` and the initializer ``MR_<STOP>_BANDS`` of an ``fs_band`` array
    (one empty band when there is none, as C has no empty initializer)."""
    board = board_limits(lim)
    lines = ["/* The stop rules' bands (maglevkit.firmware.stop_bands): the command keys",
             " * {at_lo, count_lo, hi} with which each code from MR_<STOP>_FIRST on is at the",
             " * stop (at_lo .. hi) and counts there (count_lo .. hi). */"]
    for stop in STOPS:
        first, bands = stop_bands(board, stop)
        name = stop.upper()
        lines += [f"#define MR_{name}_FIRST {first}u",
                  f"#define MR_{name}_CODES {len(bands)}u",
                  f"#define MR_{name}_BANDS {{ \\"]
        for k in range(0, max(len(bands), 1), 4):
            row = bands[k : k + 4] or [_NEVER]
            lines.append("    " + ", ".join(
                "{" + ", ".join(_i32(x) for x in band) + "}" for band in row) + ", \\")
        lines += ["}", ""]
    return lines


def _i32(x: int) -> str:
    """An int32 constant for C (the most negative one has no literal)."""
    return f"(-{-x - 1}L - 1)" if x == -(2**31) else f"{x}L"
