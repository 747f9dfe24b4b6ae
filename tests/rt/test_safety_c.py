"""The firmware's safety rules (``firmware/core/safety.c``, built for the host) against
:func:`maglevkit.rt.safety.check`: the same stop reason at the same sample, the same
command written and the same state after every sample, on one fault sequence per rule, on
random sequences around every limit, and on every A/D code with a grid of commands and
states that holds every edge of the stop bands.

The C takes the limits as data (``fs_limits``, the fields of :class:`~maglevkit.rt.safety.Limits`
in the same order) with the stops' bands (:mod:`maglevkit.firmware.stop_bands`), so each
rig and option set is passed in at run time, not compiled in. Both sides get the limits and
the inputs as the board has them, in float (:func:`~maglevkit.firmware.stop_bands.board_limits`);
a board's reading is a whole A/D code, so the C has no bad_reading rule to compare.
"""

import ctypes
import functools
import itertools
import math
import shutil
import subprocess

import numpy as np
import pytest

from maglevkit.firmware import stop_bands
from maglevkit.firmware.build import firmware_dir
from maglevkit.plant import Rig
from maglevkit.rt import safety
from maglevkit.rt.safety import SafetyOptions

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="needs a host C compiler")

PAPER = Rig.paper()

#: The C type of each field of fs_limits (firmware/core/safety.h); the rest are float.
_LIMIT_TYPES = {"adc_clips": ctypes.c_uint8, "frozen_samples": ctypes.c_uint16,
                "stop_samples": ctypes.c_uint16}


class CLimits(ctypes.Structure):
    _fields_ = [(name, _LIMIT_TYPES.get(name, ctypes.c_float)) for name in safety.Limits._fields]


class CState(ctypes.Structure):
    _fields_ = [
        ("last_code", ctypes.c_int32),
        ("same_run", ctypes.c_uint16),
        ("support_run", ctypes.c_uint16),
        ("face_run", ctypes.c_uint16),
        ("heat", ctypes.c_float),
        ("command", ctypes.c_float),
        ("cool", ctypes.c_int32),
        ("pass_lo", ctypes.c_uint16),
        ("pass_hi", ctypes.c_uint16),
    ]


class CBand(ctypes.Structure):
    _fields_ = [("at_lo", ctypes.c_int32), ("count_lo", ctypes.c_int32), ("hi", ctypes.c_int32)]


class CStop(ctypes.Structure):
    _fields_ = [("first", ctypes.c_uint16), ("count", ctypes.c_uint16),
                ("bands", ctypes.POINTER(CBand))]


class CStops(ctypes.Structure):
    _fields_ = [("support", CStop), ("face", CStop)]


#: The layout of fs_state (offsetof each field, and sizeof), asked of the compiler.
_OFFSETS = "".join(f"offsetof(fs_state, {name}), " for name, _ in CState._fields_)
_LAYOUT = f"""
#include <stddef.h>
#include "safety.h"
unsigned fs_state_layout(unsigned k) {{
    static const unsigned at[] = {{{_OFFSETS} sizeof(fs_state)}};
    return at[k];
}}
"""


@pytest.fixture(scope="module")
def c_check(tmp_path_factory):
    """fs_init and fs_check, compiled as the firmware's host build compiles the core."""
    root = tmp_path_factory.mktemp("safety-c")
    lib, layout = root / "libsafety.so", root / "layout.c"
    layout.write_text(_LAYOUT)
    core = firmware_dir() / "core"
    subprocess.run(
        ["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off",
         "-O2", "-fPIC", "-shared", f"-I{core}", "-o", str(lib), str(core / "safety.c"),
         str(layout), "-lm"],
        check=True,
    )
    so = ctypes.CDLL(str(lib))
    so.fs_init.argtypes = [ctypes.POINTER(CLimits), ctypes.POINTER(CState)]
    so.fs_check.restype = ctypes.c_uint8
    so.fs_check.argtypes = [ctypes.POINTER(CLimits), ctypes.POINTER(CStops),
                            ctypes.POINTER(CState), ctypes.c_uint16, ctypes.c_float,
                            ctypes.c_float, ctypes.POINTER(ctypes.c_float)]
    so.fs_state_layout.restype = ctypes.c_uint
    return so


def test_the_state_mirror_is_the_c_layout(c_check):
    """CState has fs_state's fields at fs_state's offsets, and its size."""
    offsets = [c_check.fs_state_layout(k) for k in range(len(CState._fields_) + 1)]
    assert offsets == [getattr(CState, n).offset for n, _ in CState._fields_] + [
        ctypes.sizeof(CState)]


@functools.lru_cache(maxsize=16)
def c_stops(lim):
    """The stops' bands of the limits ``lim`` (board limits) as fs_stops, and the arrays
    it points to (to keep alive)."""
    arrays, stops = [], []
    for stop in stop_bands.STOPS:
        first, bands = stop_bands.stop_bands(lim, stop)
        array = (CBand * max(len(bands), 1))(*(CBand(*band) for band in bands))
        arrays.append(array)
        stops.append(CStop(first, len(bands), ctypes.cast(array, ctypes.POINTER(CBand))))
    return CStops(*stops), arrays


def f32(x):
    """x as the board holds it, a float."""
    return float(np.float32(x))


def _both(so, lim, codes, commands, elapsed):
    """Run both checks sample by sample until either trips; assert they agree at every
    sample; return the reason names and the Python writes. ``lim`` are board limits."""
    c_lim, c_state, c_write = CLimits(*lim), CState(), ctypes.c_float()
    c_stop, _keep = c_stops(lim)
    so.fs_init(ctypes.byref(c_lim), ctypes.byref(c_state))
    state, reasons, writes = safety.initial_state(), [], []
    for k, (c, u, e) in enumerate(zip(codes, commands, elapsed, strict=True)):
        u, e = f32(u), f32(e)
        c_reason = so.fs_check(ctypes.byref(c_lim), ctypes.byref(c_stop),
                               ctypes.byref(c_state), int(c), u, e, ctypes.byref(c_write))
        state, reason, w = safety.check(lim, state, float(c), u, e)
        where = f"sample {k}: code {c}, command {u}, elapsed {e}"
        assert c_reason == reason, where
        assert c_write.value == w, where
        c_seen = (c_state.same_run, c_state.support_run, c_state.face_run)
        assert c_seen == (state.same_run, state.support_run, state.face_run), where
        assert c_state.heat == pytest.approx(state.heat, rel=1e-4, abs=1e-6), where
        reasons.append(safety.NAMES[reason])
        writes.append(w)
        if reason:
            break
    return reasons, writes


def _sequences(lim):
    """One sequence per rule of the check, named by the reason it must end with ("ok": it
    passes throughout): (codes, commands, elapsed)."""
    ts = lim.sample_time
    mid = float(round((lim.window_lo + lim.window_hi) / 2))
    wobble = [mid + (k % 3) for k in range(40)]  # no rule but the one under test

    def at(stop, current, n):
        base = getattr(lim, f"{stop}_code") + getattr(lim, f"{stop}_slope") * current
        return [float(round(base)) + (k % 2) for k in range(n)]

    n_stop = lim.stop_samples + 5
    above = {s: getattr(lim, f"{s}_current") + 0.02 for s in ("support", "face")}
    seqs = {
        "ok": (wobble, [0.3] * 40, [ts] * 40),
        "overrun": (wobble[:5], [0.3] * 5, [ts] * 4 + [lim.max_gap * 1.01]),
        "out_of_span/high": ([mid, math.ceil(lim.span_hi) + 1.0], [0.3] * 2, [ts] * 2),
        "bad_command": (wobble[:2], [0.3, math.nan], [ts] * 2),
        "bad_command/-inf": (wobble[:2], [0.3, -math.inf], [ts] * 2),
        "ok/clamped": (wobble[:6], [5.0, -5.0] * 3, [ts] * 6),
        # 1.7 A: the budget is not spent on a whole sample (at the peak it is, and there the
        # float sum of the C and the double of Python may fall on either side of the tie).
        "current_budget": ([mid + (k % 2) for k in range(3000)], [1.7] * 3000, [ts] * 3000),
    }
    for stop in ("support", "face"):  # a stop outside the window is the window's to trip
        codes = at(stop, above[stop], n_stop)
        if lim.window_lo <= min(codes) and max(codes) <= lim.window_hi:
            seqs[f"at_{stop}"] = (codes, [above[stop]] * n_stop, [ts] * n_stop)
    if lim.span_lo >= 1.0:  # a code below the span (a board's codes are >= 0)
        seqs["out_of_span"] = ([mid, math.floor(lim.span_lo) - 1.0], [0.3] * 2, [ts] * 2)
    if lim.adc_clips:
        seqs["adc_rail"] = ([mid, 0.0], [0.3] * 2, [ts] * 2)
        seqs["adc_rail/top"] = ([mid, lim.adc_top], [0.3] * 2, [ts] * 2)
    if lim.window_lo > lim.span_lo:
        seqs["out_of_window"] = ([mid, math.floor(lim.window_lo) - 1.0], [0.3] * 2, [ts] * 2)
        seqs["out_of_window/high"] = ([mid, math.ceil(lim.window_hi) + 1.0], [0.3] * 2,
                                      [ts] * 2)
    if lim.frozen_samples:
        n = lim.frozen_samples + 5
        seqs["frozen"] = ([mid] * n, [0.3] * n, [ts] * n)
    return seqs


#: Rigs and options whose limits turn on every rule between them.
CASES = {
    "paper": (PAPER, None),  # noisy and clipped: the frozen and rail rules on
    "paper-window": (PAPER, SafetyOptions(window=(1e-3, 2e-3))),
    "ideal": (Rig.ideal(), None),  # no noise, no rounding: frozen off, no rails
    "short-peak": (PAPER.with_(**{"coil.peak_time": 0.05}), SafetyOptions(stop_time=0.2)),
}


def test_the_cases_cover_every_rule():
    """Between them, the cases compare every rule of the check (codes 10 .. 19) that a
    board's reading can meet (not bad_reading: it is a whole A/D code)."""
    rules = {name for name, code in safety.REASONS.items() if 10 <= code <= 19} - {
        "bad_reading"}
    covered = {
        name.partition("/")[0] for rig, options in CASES.values()
        for name in _sequences(safety.limits(rig, options))
    }
    assert rules <= covered, rules - covered


@pytest.mark.parametrize("case", CASES)
def test_every_rule_trips_at_the_same_sample_in_c_and_python(c_check, case):
    rig, options = CASES[case]
    lim = stop_bands.board_limits(safety.limits(rig, options))
    for name, seq in _sequences(lim).items():
        reasons, writes = _both(c_check, lim, *seq)
        assert reasons[-1] == name.partition("/")[0], (case, name)
        if reasons[-1] != "ok":
            assert writes[-1] == 0.0 and len(reasons) < len(seq[0]) + 1


def _random_sequence(rng, lim, n):
    """n samples drawn around every limit: codes (whole, >= 0) near the span's, the
    window's and the rails' edges, in the stops' bands, repeated; commands around the hold
    currents and the peak, sometimes NaN; elapsed times around the allowed gap."""
    ts = lim.sample_time
    edges = [lim.span_lo, lim.span_hi, lim.window_lo, lim.window_hi, 0.0, lim.adc_top]
    inside = [lim.support_code, lim.face_code, (lim.window_lo + lim.window_hi) / 2]
    currents = [0.0, lim.support_current, lim.face_current, lim.continuous_current,
                lim.peak_current, -lim.peak_current, 3.0 * lim.peak_current]
    codes, commands, elapsed = [], [], []
    for _ in range(n):
        p = rng.random()
        if p < 0.3 and codes:
            c = codes[-1]  # a repeat
        else:
            near = rng.choice(edges if p < 0.33 else inside) + rng.normal(0.0, 3.0)
            c = float(max(round(near), 0))
        codes.append(c)
        q = rng.random()
        commands.append(math.nan if q < 0.01 else rng.choice(currents) + rng.normal(0.0, 0.05))
        elapsed.append(lim.max_gap * (1 + rng.random()) if rng.random() < 0.01 else ts)
    return codes, commands, elapsed


#: Random sequences compared per case (in the default suite).
RANDOM_SEQUENCES = 300


@pytest.mark.parametrize("case", CASES)
def test_c_and_python_agree_on_random_sequences_around_the_limits(c_check, case):
    rig, options = CASES[case]
    base = stop_bands.board_limits(safety.limits(rig, options))
    # Short stop and frozen counts, so that random runs reach them.
    lim = base._replace(stop_samples=3, frozen_samples=4 if base.frozen_samples else 0)
    rng = np.random.default_rng(7)
    ends = {}
    for _ in range(RANDOM_SEQUENCES):
        reasons, _ = _both(c_check, lim, *_random_sequence(rng, lim, 60))
        ends[reasons[-1]] = ends.get(reasons[-1], 0) + 1
    assert len(ends) >= 5, ends  # many rules reached, not one that always trips first


#: Rigs whose every code is compared: the random cases' and the MagnetoShield's (a
#: falling reading at the face, 10 bits).
MAGNETOSHIELD = (firmware_dir().parent / "examples" / "rigs" / "magnetoshield.toml")
EVERY_CODE = {**CASES, "magnetoshield": (MAGNETOSHIELD, None)}


def _state_commands(lim):
    """Commands a state holds (floats within +-peak, as every write is): both zeros, the
    peak, each stop's hold current and the floats either side, spread values."""
    peak = lim.peak_current
    near = [stop_bands.key_float(stop_bands.order_key(x) + d)
            for x in (lim.support_current, lim.face_current, peak, -peak) for d in (-1, 0, 1)]
    spread = [f32(x) for x in np.linspace(-peak, peak, 9)]
    return [i for i in [0.0, -0.0, *near, *spread] if -peak <= i <= peak]


def _band_edges(lim):
    """For each code in a stop band, the commands at the band's edges and beside them:
    where the code comes to the stop, where it starts to count there, where it leaves."""
    edges = {}
    peak = lim.peak_current
    for stop in stop_bands.STOPS:
        first, bands = stop_bands.stop_bands(lim, stop)
        for k, (at_lo, count_lo, hi) in enumerate(bands):
            keys = [at_lo - 1, at_lo, count_lo - 1, count_lo, hi, hi + 1] if at_lo <= hi else []
            edges.setdefault(first + k, []).extend(
                i for i in map(stop_bands.key_float, keys) if -peak <= i <= peak)
    return edges


@pytest.mark.parametrize("case", EVERY_CODE)
def test_every_code_takes_the_decisions_of_python(c_check, case):
    """Every A/D code from 0 past the top, with states that hold each command of a grid
    and, for a code in a stop band, the commands at the band's edges and beside them
    (where it comes to the stop, starts to count, leaves), each with the stop counts at
    0, 1, one below the trip edge and at it (so a count goes up, down, to 0 and trips); on
    a repeat at the frozen rule's edge or not, with heat spent or not; this sample's
    command cycles through the command rules' edges. The C and Python take the same
    decision, write the same command and keep the same counts at every one."""
    rig, options = EVERY_CODE[case]
    rig = Rig.from_toml(rig) if isinstance(rig, type(MAGNETOSHIELD)) else rig
    lim = stop_bands.board_limits(safety.limits(rig, options))
    c_lim, c_stop, c_write = CLimits(*lim), c_stops(lim)[0], ctypes.c_float()
    fresh = CState()
    c_check.fs_init(ctypes.byref(c_lim), ctypes.byref(fresh))

    def nxt(x):
        """The next float above ``x``."""
        return stop_bands.key_float(stop_bands.order_key(x) + 1)

    cool = min(lim.continuous_current, lim.peak_current)
    commands = [0.3, -0.3, cool, nxt(cool), -cool, -nxt(cool), lim.peak_current,
                nxt(lim.peak_current), -nxt(lim.peak_current), 3 * lim.peak_current,
                math.nan, math.inf, -math.inf, 0.0, -0.0]
    heats = [0.0, f32(lim.budget / 2), lim.budget]
    grid, edges = _state_commands(lim), _band_edges(lim)
    top = int(lim.adc_top) + 3
    n = 0
    seen = set()
    runs = sorted({0, 1, lim.stop_samples - 1, lim.stop_samples})
    for code in range(top):
        for i, run in itertools.product(grid + edges.get(code, []), runs):
            n += 1
            repeat = n % 3 == 0
            same = lim.frozen_samples if repeat else 1
            last = code if repeat else code - 1
            heat, u = heats[n // 7 % 3], f32(commands[n % len(commands)])
            if heat and abs(u) == nxt(cool):
                # one float over the rating adds 7e-11 A^2 s, below the float sum's rounding
                # at the budget (2e-7 at 3.64): the board's float I^2t and the double of
                # Python may fall either side of that tie, so it is not compared
                u = f32(0.9 * lim.peak_current)
            c_state = CState.from_buffer_copy(fresh)
            c_state.last_code, c_state.same_run = last, same
            c_state.support_run = c_state.face_run = run
            c_state.heat, c_state.command = heat, i
            state = safety.State(float(last) if last >= 0 else math.nan, same, run, run,
                                 heat, i)
            c_reason = c_check.fs_check(ctypes.byref(c_lim), ctypes.byref(c_stop),
                                        ctypes.byref(c_state), code, u, lim.sample_time,
                                        ctypes.byref(c_write))
            after, reason, w = safety.check(lim, state, float(code), u, lim.sample_time)
            where = (code, i, u, heat, run, same)
            assert c_reason == reason, where
            assert c_write.value == w or (math.isnan(w) and math.isnan(c_write.value)), where
            if reason == 0:
                c_seen = (c_state.same_run, c_state.support_run, c_state.face_run)
                assert c_seen == (after.same_run, after.support_run, after.face_run), where
                assert c_state.command == after.command, where
            seen.add(reason)
    names = {safety.NAMES[r] for r in seen}
    assert {"ok", "bad_command", "current_budget"} <= names, names
    for stop in stop_bands.STOPS:  # each stop a passing code can be at trips somewhere
        assert (f"at_{stop}" in names) == bool(stop_bands.stop_bands(lim, stop)[1]), names
