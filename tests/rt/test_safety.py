"""The safety specification: limits derived from the rig, checked against closed forms of
the sensor model; each rule of the check, alone and in its order."""

import math

import numpy as np
import pytest

from maglevkit.errors import MaglevError
from maglevkit.plant import Rig, kernels
from maglevkit.rt import safety
from maglevkit.rt.safety import REASONS, SafetyOptions, check, initial_state

PAPER = Rig.paper()
LIM = safety.limits(PAPER)
STEP = 5.0 / 4096  # the paper's A/D step, V
TS = PAPER.sample_time
MID = 3200.0  # a healthy code (about 1.7 mm)


def _run(lim, codes, commands, elapsed=TS, state=None):
    """Feed a sequence of (code, command); return (reason name, index of the trip, state)."""
    state = initial_state() if state is None else state
    for k, (c, u) in enumerate(zip(codes, commands, strict=True)):
        state, reason, _ = check(lim, state, c, u, elapsed)
        if reason:
            return safety.NAMES[reason], k, state
    return "ok", None, state


def test_limits_of_the_paper_rig_follow_the_sensor_model():
    noise = 6 * PAPER.sensor.noise_std / STEP + 1  # 6 sigma plus one code, codes
    # The support reads the Hall sensor's upper rail, 4.2 V; the face, the closed form of
    # the magnet's field at distance + h, plus the coil's feedthrough per ampere.
    assert LIM.support_code == pytest.approx(4.2 / STEP, abs=1e-9)
    s = PAPER.sensor
    m = PAPER.magnet
    d = s.distance + PAPER.stops.z_max
    dh = d + m.height
    b = m.bscale * (dh / math.hypot(dh, m.radius) - d / math.hypot(d, m.radius))
    assert LIM.face_code == pytest.approx((s.null_voltage + s.sensitivity * b) / STEP, rel=1e-12)
    assert LIM.face_slope == pytest.approx(s.sensitivity * s.feedthrough / STEP, rel=1e-9)
    assert LIM.support_slope == pytest.approx(0.0, abs=1e-9)  # clipped: no feedthrough
    assert LIM.support_width == pytest.approx(noise)  # within 0.1 mm of the support: the rail
    # The span: from the face at 0 A to the rail, each widened by the noise margin.
    assert LIM.span_lo == pytest.approx(LIM.face_code - noise)
    assert LIM.span_hi == pytest.approx(LIM.support_code + noise)
    # Hold currents: eq. (3) at gap h and at gap 0.
    f = PAPER.force
    for gap, i_hold in ((PAPER.h, LIM.support_current), (0.0, LIM.face_current)):
        phi = f.C / (f.c0 + f.c1 * gap + f.c2 * gap**2)
        assert i_hold == pytest.approx(PAPER.mass * PAPER.gravity / phi, rel=1e-12)
    assert (LIM.peak_current, LIM.continuous_current, LIM.budget) == (2.0, 0.6, pytest.approx(3.64))
    assert LIM.max_gap == pytest.approx(11 * TS)
    assert (LIM.frozen_samples, LIM.stop_samples) == (50, 1500)
    assert LIM.adc_clips == 1 and LIM.adc_top == 4095


def test_the_frozen_rule_needs_noise():
    assert safety.limits(Rig.ideal()).frozen_samples == 0  # no noise: a repeat is normal
    quiet = PAPER.with_(**{"sensor.noise_std": 0.5e-3})  # 0.41 codes rms: repeats are common
    assert safety.limits(quiet).frozen_samples == 0
    # 1 mV is 0.82 codes: the central code's chance is 0.458, and 0.458**50 < 1e-12.
    p = math.erf(0.5 / (math.sqrt(2) * PAPER.sensor.noise_std / STEP))
    assert p == pytest.approx(0.458, abs=1e-3) and p**50 < safety.FROZEN_FALSE_RATE


def test_the_window_is_the_codes_whose_calibrated_position_lies_in_it():
    lim = safety.limits(PAPER, SafetyOptions(window=(1e-3, 2e-3)))
    sp = PAPER.sensor_params()
    codes = np.arange(4096.0)
    z = np.array([kernels.calibrate(sp, c * STEP, 0.0) for c in codes])
    inside = codes[(z >= 1e-3) & (z <= 2e-3)]
    assert (lim.window_lo, lim.window_hi) == (inside.min(), inside.max())
    assert safety.limits(PAPER, SafetyOptions(window=(-1e-3, 5e-3))).window_lo == math.ceil(
        LIM.span_lo
    )
    with pytest.raises(MaglevError, match="holds none of the readings"):
        safety.limits(PAPER, SafetyOptions(window=(8e-3, 9e-3)))


@pytest.mark.parametrize(
    ("code", "elapsed", "reason"),
    [
        (MID, 11.5 * TS, "overrun"),
        (math.nan, TS, "bad_reading"),
        (math.inf, TS, "bad_reading"),
        (-math.inf, TS, "bad_reading"),
        (0.0, TS, "adc_rail"),
        (4095.0, TS, "adc_rail"),
        (2000.0, TS, "out_of_span"),
        (3447.0, TS, "out_of_span"),
        (math.nan, 20 * TS, "overrun"),  # the rules apply in the order of their codes
    ],
)
def test_one_sample_trips(code, elapsed, reason):
    state, trip, write = check(LIM, initial_state(), code, 0.3, elapsed)
    assert safety.NAMES[trip] == reason and write == 0.0
    assert state == initial_state()


def test_a_healthy_sample_passes_and_is_remembered():
    state, trip, write = check(LIM, initial_state(), MID, 0.3, TS)
    assert (trip, write) == (0, 0.3)
    assert state == safety.State(MID, 1, 0, 0, 0.0, 0.3)


def test_window():
    lim = safety.limits(PAPER, SafetyOptions(window=(1e-3, 2e-3)))
    assert _run(lim, [lim.window_lo - 1], [0.3])[:2] == ("out_of_window", 0)
    assert _run(lim, [lim.window_lo, lim.window_hi], [0.3, 0.3])[0] == "ok"


def test_frozen_trips_on_the_repeat_after_frozen_samples():
    n = LIM.frozen_samples
    assert _run(LIM, [MID] * (n + 5), [0.3] * (n + 5))[:2] == ("frozen", n)
    varied = [MID + (k % 2) for k in range(3 * n)]
    assert _run(LIM, varied, [0.3] * len(varied))[0] == "ok"


@pytest.mark.parametrize("stop", ["support", "face"])
def test_stuck_at_a_stop_trips_only_with_a_command_that_holds_it_there(stop):
    n = LIM.stop_samples
    hold = getattr(LIM, f"{stop}_current")
    above, below = hold + 0.02, hold - 0.02
    base = getattr(LIM, f"{stop}_code")
    slope = getattr(LIM, f"{stop}_slope")
    # Alternate two codes so the frozen rule stays out of it.
    codes = [base + slope * above + (k % 2) for k in range(n + 10)]
    assert _run(LIM, codes, [above] * len(codes))[:2] == (f"at_{stop}", n + 1)
    codes_below = [base + slope * below + (k % 2) for k in range(n + 10)]
    assert _run(LIM, codes_below, [below] * len(codes_below))[0] == "ok"
    # Leaving the band restarts the count.
    broken = codes[: n // 2] + [MID] + codes[: n // 2 + 5]
    assert _run(LIM, broken, [above] * len(broken))[0] == "ok"


@pytest.mark.parametrize("stop", ["support", "face"])
def test_the_stop_count_goes_down_on_a_dip_and_restarts_off_the_stop(stop):
    """The up/down rule as stated: a sample at the stop counts up with the held command
    above the hold current, takes one back at or below it (not below 0), and restarts
    the count at 0 away from the stop."""
    n = LIM.stop_samples
    hold = getattr(LIM, f"{stop}_current")
    above, below = hold + 0.02, hold - 0.02
    code = getattr(LIM, f"{stop}_code") + getattr(LIM, f"{stop}_slope") * above
    codes = [code + (k % 2) for k in range(n + 20)]  # alternate: no frozen trip

    def counts(commands, codes=codes):
        """The count after each sample (the command held is the previous sample's)."""
        state, out = initial_state(), []
        for c, u in zip(codes, commands, strict=False):
            state, reason, _ = check(LIM, state, c, u, TS)
            out.append(getattr(state, f"{stop}_run") if reason == 0 else reason)
        return out

    # Sample 0 holds 0 A (below): 0, not -1. Samples 1..10 count up; sample 11 holds the
    # dip: one back, 9; then up again.
    dip = [above] * 10 + [below] + [above] * (n + 9)
    seen = counts(dip)
    assert seen[:14] == [0, *range(1, 11), 9, 10, 11]
    # Without the dip the (n + 1)-th count trips at sample n + 1; the dip costs two samples.
    assert _run(LIM, codes, [above] * len(codes))[:2] == (f"at_{stop}", n + 1)
    assert _run(LIM, codes, dip)[:2] == (f"at_{stop}", n + 3)
    # Off the stop for one sample: the count restarts from 0.
    away = codes[:11] + [MID] + codes[12:]
    assert counts([above] * len(away), away)[9:14] == [9, 10, 0, 1, 2]
    assert _run(LIM, away, [above] * len(away))[:2] == (f"at_{stop}", n + 12)


def test_commands_are_clamped_and_a_bad_command_trips():
    for u, write in ((5.0, 2.0), (-5.0, -2.0), (0.4, 0.4)):
        assert check(LIM, initial_state(), MID, u, TS)[1:] == (0, write)
    assert _run(LIM, [MID], [math.nan])[:2] == ("bad_command", 0)
    assert _run(LIM, [MID], [math.inf])[:2] == ("bad_command", 0)


def test_the_current_budget():
    # At 1.5 A the heat grows by (1.5^2 - 0.6^2) Ts per sample: 3.64 A^2 s are spent after
    # 3.64 / 1.89e-3 = 1925.9 samples, so sample 1926 (index 1925) trips.
    n = 2000
    codes = [MID + (k % 2) for k in range(n)]
    reason, k, _ = _run(LIM, codes, [1.5] * n)
    assert (reason, k) == ("current_budget", 1925)
    # At the peak (commands of 5 A are clamped to 2 A) the budget lasts peak_time = 1 s.
    reason, k, _ = _run(LIM, codes, [5.0] * n)
    assert reason == "current_budget" and abs(k - 1000) <= 1
    # Below the continuous rating the heat drains, and never below 0.
    _, _, state = _run(LIM, codes[:500], [1.5] * 500)
    assert state.heat == pytest.approx(500 * 1.89e-3)
    # ... at (0.6^2 - 0.3^2) Ts per sample: 0.945 A^2 s drain in 3500 samples.
    _, _, state = _run(LIM, codes[:1000], [0.3] * 1000, state=state)
    assert state.heat == pytest.approx(0.945 - 1000 * 0.27e-3)
    _, _, state = _run(LIM, codes * 2, [0.3] * 4000, state=state)
    assert state.heat == 0.0


def test_reading_code_is_the_adc_code():
    sp = PAPER.sensor_params()
    assert safety.reading_code(sp, 2.5) == 2048.0
    assert safety.reading_code(sp, 2.5 + 0.4 * STEP) == 2048.0
    assert safety.reading_code(sp, 9.0) == 4095.0 and safety.reading_code(sp, -1.0) == 0.0
    assert math.isnan(safety.reading_code(sp, math.nan))
    assert safety.reading_code(sp, math.inf) == math.inf
    assert math.isnan(safety.reading_code(sp, "garbage"))
    assert math.isnan(safety.reading_code(sp, None))
    ideal = Rig.ideal().sensor_params()
    assert safety.reading_code(ideal, 6.0) == pytest.approx(6.0 / STEP)  # unclipped


def test_reasons_and_options():
    assert list(REASONS.values()) == sorted(REASONS.values())  # rules in order of their codes
    assert all(name in safety.MEANINGS for name in REASONS if name != "ok")
    with pytest.raises(MaglevError, match="stop_time"):
        SafetyOptions(stop_time=0)
    with pytest.raises(MaglevError, match="window"):
        SafetyOptions(window=(2e-3, 1e-3))
    with pytest.raises(MaglevError, match="SafetyStop reason"):
        safety.SafetyStop("completed")
    assert safety.SafetyStop("watchdog", "no write for 5 ms").reason == "watchdog"


@pytest.mark.parametrize("change", [
    {"force.c0": 1e-320},  # found by benchmarks/fuzz_cli.py: ZeroDivisionError
    {"magnet.radius": 1e-320},
    {"magnet.height": 1e-320},
    {"coil.peak_current": 1e308},  # OverflowError
    {"sensor.noise_std": 1e308},  # infinite noise margins
])
def test_an_absurd_rig_gives_one_line_not_an_arithmetic_error(change):
    rig = PAPER.with_(**change)
    with pytest.raises(MaglevError, match="the rig's model gives") as info:
        safety.limits(rig)
    assert "\n" not in str(info.value)
