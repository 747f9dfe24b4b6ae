"""The claims' verdict rules, on synthetic data: each rule must be able to flip both ways."""

import numpy as np
import pytest

from maglevkit.experiments import claims as C

MM = 1e-3
SWEEP = np.round(np.arange(0.6, 2.61, 0.1), 6) * MM


def held_between(lo_mm, hi_mm):
    return (SWEEP >= lo_mm * MM - 1e-9) & (SWEEP <= hi_mm * MM + 1e-9)


def rng(lo_mm, hi_mm):
    return C.operating_range(SWEEP, held_between(lo_mm, hi_mm), anchor=1.0 * MM)


def test_verdict_rule():
    ok = C.Check("a", 1.0, "", "x", True)
    part = C.Check("b", 1.0, "", "x", False, partial=True)
    bad = C.Check("c", 1.0, "", "x", False)
    assert C.verdict_of([ok, ok]) == C.REPRODUCED
    assert C.verdict_of([ok, bad]) == C.PARTLY
    assert C.verdict_of([part]) == C.PARTLY
    assert C.verdict_of([bad, bad]) == C.NOT_REPRODUCED
    assert C.verdict_of([]) == C.NOT_REPRODUCED


def test_operating_range_picks_the_block_around_the_anchor():
    held = held_between(0.8, 1.4) | held_between(2.0, 2.6)
    r = C.operating_range(SWEEP, held, anchor=1.0 * MM)
    assert (r.low, r.high) == pytest.approx((0.8 * MM, 1.4 * MM))
    d = r.to_dict()
    assert d["low_mm"] == pytest.approx(0.8) and d["high_mm"] == pytest.approx(1.4)
    assert len(d["held_mm"]) == 7 + 7
    # anchor not held: the longest block
    r2 = C.operating_range(SWEEP, held_between(1.5, 2.6), anchor=1.0 * MM)
    assert (r2.low, r2.high) == pytest.approx((1.5 * MM, 2.6 * MM))
    empty = C.operating_range(SWEEP, np.zeros(SWEEP.size, bool), anchor=1.0 * MM)
    assert empty.empty and empty.to_dict()["low_mm"] is None and empty.describe() == "none"


@pytest.mark.parametrize(
    ("ts", "verdict"),
    [(0.16, C.REPRODUCED), (0.19, C.REPRODUCED), (0.22, C.PARTLY), (0.40, C.NOT_REPRODUCED)],
)
def test_pd_settling_flips(ts, verdict):
    assert C.pd_settling(ts, 1.0 * MM).verdict == verdict


def test_pd_settling_nan_fails():
    assert C.pd_settling(float("nan"), 1.0 * MM).verdict == C.NOT_REPRODUCED


def test_pd_range_flips():
    assert C.pd_range(rng(0.6, 1.4)).verdict == C.REPRODUCED
    assert C.pd_range(rng(0.6, 1.5)).verdict == C.REPRODUCED
    assert C.pd_range(rng(0.6, 2.0)).verdict == C.PARTLY  # fails, but too late
    assert C.pd_range(rng(0.6, 2.6)).verdict == C.PARTLY  # holds 1-1.2, never fails
    assert C.pd_range(rng(1.5, 2.6)).verdict == C.NOT_REPRODUCED
    d = C.pd_range(rng(0.6, 1.4)).to_dict()
    assert d["range"]["high_mm"] == pytest.approx(1.4)


def test_mpd_range_flips():
    sp = np.array([1.0, 1.25, 1.5, 1.75, 2.0]) * MM
    growing = np.array([0.01, 0.03, 0.05, 0.08, 0.1]) * MM
    flat = np.full(5, 0.01 * MM)
    assert C.mpd_range(rng(0.6, 2.6), sp, growing).verdict == C.REPRODUCED
    assert C.mpd_range(rng(0.6, 2.6), sp, -growing).verdict == C.REPRODUCED  # magnitude
    assert C.mpd_range(rng(0.6, 2.6), sp, flat).verdict == C.PARTLY
    assert C.mpd_range(rng(0.6, 1.3), sp, growing[::-1]).verdict == C.NOT_REPRODUCED


def test_tdc_range_flips():
    assert C.tdc_range(rng(1.0, 2.0)).verdict == C.REPRODUCED
    assert C.tdc_range(rng(0.9, 2.1)).verdict == C.REPRODUCED
    assert C.tdc_range(rng(0.6, 2.6)).verdict == C.PARTLY  # wider than the paper's
    assert C.tdc_range(rng(0.6, 1.2)).verdict == C.NOT_REPRODUCED


def test_disturbance_flips():
    good = C.Recovery("levitating", 0.01 * MM, 1e-6)
    lost = C.Recovery("fell", 1.5 * MM, 1e-3)
    off = C.Recovery("levitating", 0.5 * MM, 1e-3)
    bumped = C.Recovery("hit_solenoid", 0.01 * MM, 1e-3)
    assert C.disturbance(good, lost).verdict == C.REPRODUCED
    assert C.disturbance(good, off).verdict == C.REPRODUCED
    assert C.disturbance(bumped, off).verdict == C.PARTLY
    assert C.disturbance(good, good).verdict == C.PARTLY
    assert C.disturbance(lost, good).verdict == C.NOT_REPRODUCED
    assert "hit_solenoid" in bumped.describe() and "fell" not in good.describe()
    stuck = C.Recovery("hit_solenoid", 0.0, 0.0, aloft=False)
    assert C.disturbance(stuck, good).verdict == C.NOT_REPRODUCED
    assert "not levitating before" in stuck.describe()


def test_added_mass_flips():
    shifted = C.Load(True, -0.3 * MM, 0.3 * MM)
    fell = C.Load(False, -1.5 * MM, 1.5 * MM)
    follows = C.Load(True, 0.0, 0.001 * MM)

    def claim(mpd, tdc):
        return C.added_mass({"start": (mpd, tdc), "step": (mpd, tdc)})

    assert claim(shifted, follows).verdict == C.REPRODUCED
    assert len(claim(shifted, follows).checks) == 4
    assert claim(fell, follows).verdict == C.PARTLY
    assert claim(follows, follows).verdict == C.PARTLY
    assert claim(follows, shifted).verdict == C.NOT_REPRODUCED
    assert claim(follows, fell).verdict == C.NOT_REPRODUCED


def test_force_claim_flips():
    ex = np.linspace(0.05, 0.01, 20)
    assert C.force_theory_vs_exp(ex * 1.3, ex).verdict == C.REPRODUCED
    assert C.force_theory_vs_exp(ex * 1.02, ex).verdict == C.NOT_REPRODUCED


def test_claim_dict_is_json_ready():
    import json

    claim = C.pd_settling(float("nan"), 1.0 * MM)
    d = json.loads(json.dumps(claim.to_dict()))
    assert d["id"] == "pd-settling" and d["verdict"] == C.NOT_REPRODUCED
    assert d["checks"][0]["value"] is None and d["checks"][0]["status"] == "fail"
    assert set(C.STATEMENTS) == set(C.CLAIM_IDS)
