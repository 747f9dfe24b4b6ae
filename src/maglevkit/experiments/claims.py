"""The paper's section-4 claims, and the rules that give each a verdict from simulated data.

A claim is tested by one or more *checks*. Each check compares one simulated number
with a criterion whose tolerance is part of the check's text, so a reader sees the
number and the tolerance side by side. The verdict of a claim is derived from its
checks by one rule, the same for every claim:

- ``reproduced``: every check passes;
- ``partly``: some checks pass (or a check passes only within its wider, partial
  tolerance), others fail;
- ``not reproduced``: no check passes, even partially.

No verdict is ever set by hand: :attr:`Claim.verdict` is computed from the checks, and
the checks are computed from the data by the functions below. Each function takes plain
numbers and arrays (no simulation), so the rules can be tested on synthetic data.

Claim ids are stable: :data:`CLAIM_IDS`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from maglevkit.validate import finite_array

REPRODUCED = "reproduced"
PARTLY = "partly"
NOT_REPRODUCED = "not reproduced"

#: The stable ids of the claims, in report order.
CLAIM_IDS: tuple[str, ...] = (
    "pd-settling",
    "pd-range",
    "mpd-range",
    "tdc-range",
    "disturbance",
    "added-mass",
    "force-theory-vs-exp",
)

#: What the paper states, per claim id (section 4 and section 2, Fig. 5).
STATEMENTS: dict[str, str] = {
    "pd-settling": "PD control has a fast settling time of 0.16 s (Fig. 10a).",
    "pd-range": "PD becomes unstable over a position of about 1.4 mm; "
    "its operating range is 1-1.4 mm (Fig. 10a, abstract).",
    "mpd-range": "Modified (model-following) PD with wn = 4.5 rad/s, zeta = 0.89 is stable "
    "over 1.4 mm, with a steady-state error that grows with the set-point (Fig. 10b).",
    "tdc-range": "TDC with the reduced-order observer operates from 1 mm to 2 mm (Fig. 11).",
    "disturbance": "After a 3 mm impulse disturbance at 5 s, TDC rejects it and becomes "
    "stable; the modified PD cannot reject it (Fig. 12).",
    "added-mass": "With an additional 2.2 g, the modified PD keeps a steady-state error; "
    "TDC follows the reference model (Fig. 13).",
    "force-theory-vs-exp": "The theoretical force (eq. 2) and the experimental law (eq. 3) "
    "differ (Fig. 5).",
}


@dataclass(frozen=True)
class Check:
    """One comparison of a simulated number with a stated criterion.

    Attributes
    ----------
    name : str
        What is measured, e.g. ``"PD settling time at 1.0 mm"``.
    value : float
        The simulated number, in ``unit``; NaN when it could not be measured (the
        check then fails).
    unit : str
        The unit of ``value`` as a person reads it (``"s"``, ``"mm"``, ``""``).
    criterion : str
        The rule with its tolerance, e.g. ``"|t_s - 0.16 s| <= 0.04 s"``.
    passed : bool
        Whether ``value`` meets ``criterion``.
    partial : bool
        Whether ``value`` meets the check's wider, partial tolerance (always True when
        ``passed``; False for a check that has no partial tolerance and fails).
    """

    name: str
    value: float
    unit: str
    criterion: str
    passed: bool
    partial: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "passed", bool(self.passed))
        object.__setattr__(self, "partial", bool(self.partial or self.passed))

    @property
    def status(self) -> str:
        """``"pass"``, ``"partial"`` or ``"fail"``."""
        return "pass" if self.passed else ("partial" if self.partial else "fail")

    def to_dict(self) -> dict:
        """A JSON-ready dict (NaN becomes None)."""
        return {
            "name": self.name,
            "value": None if not np.isfinite(self.value) else float(self.value),
            "unit": self.unit,
            "criterion": self.criterion,
            "status": self.status,
        }


def verdict_of(checks: Sequence[Check]) -> str:
    """The verdict rule: all pass -> reproduced; none even partly -> not reproduced; else partly."""
    if not checks:
        return NOT_REPRODUCED
    if all(c.passed for c in checks):
        return REPRODUCED
    if any(c.partial for c in checks):
        return PARTLY
    return NOT_REPRODUCED


@dataclass(frozen=True)
class Claim:
    """A claim of the paper, its checks on the simulation, and the assumptions behind them.

    Attributes
    ----------
    id : str
        One of :data:`CLAIM_IDS`.
    statement : str
        What the paper states.
    simulated : str
        The simulated figure, in words and numbers (one line).
    checks : tuple of Check
        The checks the verdict is computed from.
    assumptions : str
        The modelling assumptions under which the checks were made.
    """

    id: str
    statement: str
    simulated: str
    checks: tuple[Check, ...]
    assumptions: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        """:func:`verdict_of` the checks."""
        return verdict_of(self.checks)

    @property
    def tolerance(self) -> str:
        """The checks' criteria, joined: the tolerances the verdict was judged with."""
        return "; ".join(c.criterion for c in self.checks)

    def to_dict(self) -> dict:
        """A JSON-ready dict: id, statement, simulated value, verdict, checks, assumptions."""
        return {
            "id": self.id,
            "statement": self.statement,
            "simulated": self.simulated,
            "verdict": self.verdict,
            "checks": [c.to_dict() for c in self.checks],
            "assumptions": self.assumptions,
            **self.extra,
        }


def _fmt(x: float) -> str:
    return "n/a" if not np.isfinite(x) else f"{x:.3g}"


# --------------------------------------------------------------------------------------
# Operating ranges
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OperatingRange:
    """The set-points a controller holds, from a sweep.

    Attributes
    ----------
    setpoints : ndarray, shape (n,)
        The swept set-points in m, increasing.
    held : ndarray of bool, shape (n,)
        Whether each set-point was held.
    low, high : float
        The ends of the operating range in m: the contiguous block of held set-points
        that contains ``anchor`` (or, if ``anchor`` is not held, the longest block).
        NaN when nothing is held.
    """

    setpoints: np.ndarray
    held: np.ndarray
    low: float
    high: float

    @property
    def empty(self) -> bool:
        """True when no set-point is held."""
        return not np.isfinite(self.low)

    def to_dict(self) -> dict:
        """A JSON-ready dict with the range in mm and the held set-points in mm."""
        mm = 1e3
        return {
            "low_mm": None if self.empty else round(self.low * mm, 6),
            "high_mm": None if self.empty else round(self.high * mm, 6),
            "held_mm": [round(float(s) * mm, 6) for s in self.setpoints[self.held]],
            "swept_mm": [round(float(s) * mm, 6) for s in self.setpoints],
        }

    def describe(self) -> str:
        """``"a-b mm"`` or ``"none"``."""
        return "none" if self.empty else f"{self.low * 1e3:.2g}-{self.high * 1e3:.2g} mm"


def operating_range(setpoints, held, anchor: float) -> OperatingRange:
    """The contiguous block of held set-points around ``anchor``.

    Parameters
    ----------
    setpoints : array_like, shape (n,)
        Swept set-points in m, increasing.
    held : array_like of bool, shape (n,)
        Whether each was held.
    anchor : float
        The set-point in m the block must contain (the design point, 1 mm); the nearest
        swept set-point stands for it. If it is not held, the longest block is used.

    Returns
    -------
    OperatingRange
    """
    sp = finite_array("setpoints", setpoints, (None,))
    ok = np.asarray(held, dtype=bool)
    if ok.shape != sp.shape:
        raise ValueError(f"held must have shape {sp.shape}; got {ok.shape}")
    blocks: list[tuple[int, int]] = []
    start = None
    for k, h in enumerate(ok):
        if h and start is None:
            start = k
        if not h and start is not None:
            blocks.append((start, k - 1))
            start = None
    if start is not None:
        blocks.append((start, len(ok) - 1))
    if not blocks:
        return OperatingRange(sp, ok, float("nan"), float("nan"))
    k0 = int(np.argmin(np.abs(sp - anchor)))
    around = [b for b in blocks if b[0] <= k0 <= b[1]]
    lo, hi = around[0] if around else max(blocks, key=lambda b: b[1] - b[0])
    return OperatingRange(sp, ok, float(sp[lo]), float(sp[hi]))


# --------------------------------------------------------------------------------------
# The rules, one per claim
# --------------------------------------------------------------------------------------

#: Settling-time tolerance of claim pd-settling, relative to the paper's 0.16 s.
SETTLING_TOL = 0.25
#: The partial tolerance: a settling time within 2x of the full tolerance.
SETTLING_PARTIAL_TOL = 0.5
#: How close (m) a simulated range edge must be to the paper's to reproduce it.
EDGE_TOL = 0.15e-3
#: The smallest error (m) that counts as "a steady-state error" (claims 2 and 5); about
#: fifteen A/D steps of the default Hall sensor's position reading near 1.5 mm.
SSE_FLOOR = 0.05e-3


def check_settling(name: str, settling_time: float, paper: float = 0.16) -> Check:
    """A settling time in s against the paper's, within :data:`SETTLING_TOL` (relative).

    Passes when ``|t_s - paper| <= SETTLING_TOL * paper``; partial within
    ``SETTLING_PARTIAL_TOL * paper``. A NaN (never settled) fails.
    """
    tol, ptol = SETTLING_TOL * paper, SETTLING_PARTIAL_TOL * paper
    d = abs(settling_time - paper) if np.isfinite(settling_time) else np.inf
    return Check(
        name,
        settling_time,
        "s",
        f"|t_s - {paper:g} s| <= {tol:.2g} s (partly: <= {ptol:.2g} s)",
        d <= tol,
        d <= ptol,
    )


def pd_settling(settling_time: float, setpoint: float) -> Claim:
    """Claim 1a from PD's 2 % settling time (s) at ``setpoint`` (m), after the step."""
    c = check_settling(f"PD settling time (2 %) at {setpoint * 1e3:.2g} mm", settling_time)
    return Claim(
        "pd-settling",
        STATEMENTS["pd-settling"],
        f"t_s = {_fmt(settling_time)} s at {setpoint * 1e3:.2g} mm",
        (c,),
    )


def check_edge(
    name: str, rng: OperatingRange, paper: float, upper: bool, partial_if_bounded: bool = False
) -> Check:
    """An end of ``rng`` (m) within :data:`EDGE_TOL` of ``paper`` (m).

    ``upper`` picks the upper end, else the lower. With ``partial_if_bounded``, the check
    is partial when the range ends inside the sweep (the controller does fail somewhere
    past the design point) but not within tolerance.
    """
    edge, limit = (rng.high, rng.setpoints[-1]) if upper else (rng.low, rng.setpoints[0])
    word = "upper" if upper else "lower"
    ok = not rng.empty and abs(edge - paper) <= EDGE_TOL + 1e-12
    crit = f"|{word} - {paper * 1e3:g} mm| <= {EDGE_TOL * 1e3:g} mm"
    part = False
    if partial_if_bounded:
        part = not rng.empty and edge != limit
        crit += f" (partly: ends inside the sweep, not at {limit * 1e3:g} mm)"
    return Check(name, edge * 1e3, "mm", crit, ok, part)


def check_holds(name: str, rng: OperatingRange, lo: float, hi: float) -> Check:
    """Every swept set-point in [lo, hi] (m) is held; partial when at least half are."""
    sel = (rng.setpoints >= lo - 1e-12) & (rng.setpoints <= hi + 1e-12)
    frac = float(np.mean(rng.held[sel])) if np.any(sel) else float("nan")
    return Check(
        name,
        frac,
        "",
        f"fraction of set-points in {lo * 1e3:g}-{hi * 1e3:g} mm held = 1 (partly: >= 0.5)",
        frac == 1.0,
        np.isfinite(frac) and frac >= 0.5,
    )


def pd_range(rng: OperatingRange, *, paper_high: float = 1.4e-3, held_at: float = 1.2e-3) -> Claim:
    """Claim 1b: PD holds at ``held_at`` and fails above about ``paper_high`` (m)."""
    checks = (
        check_holds("PD holds at 1-1.2 mm", rng, 1.0e-3, held_at),
        check_edge("PD upper limit", rng, paper_high, upper=True, partial_if_bounded=True),
    )
    return Claim(
        "pd-range",
        STATEMENTS["pd-range"],
        f"PD range {rng.describe()}",
        checks,
        extra={"range": rng.to_dict()},
    )


def check_increasing(name: str, x, y, min_rise: float) -> Check:
    """``y`` grows with ``x``: positive Spearman correlation and a total rise >= ``min_rise``.

    ``x`` and ``y`` (n,) in SI; the value reported is the rise ``y[-1] - y[0]`` in mm (of
    the fitted line over the span of x). Partial: positive correlation only.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    good = np.isfinite(x) & np.isfinite(y)
    x, y = x[good], y[good]
    if x.size < 3:
        return Check(name, float("nan"), "mm", "needs >= 3 held set-points", False)
    rx = np.argsort(np.argsort(x))
    ry = np.argsort(np.argsort(y))
    rho = float(np.corrcoef(rx, ry)[0, 1]) if np.ptp(ry) > 0 else 0.0
    slope = np.polyfit(x, y, 1)[0]
    rise = float(slope * np.ptp(x))
    return Check(
        name,
        rise * 1e3,
        "mm",
        f"Spearman rho > 0.5 and fitted rise >= {min_rise * 1e3:g} mm (partly: rho > 0)",
        rho > 0.5 and rise >= min_rise,
        rho > 0,
    )


def mpd_range(rng: OperatingRange, setpoints, sse, pd_high: float = 1.4e-3) -> Claim:
    """Claim 2: modified PD holds above ``pd_high`` and its |steady-state error| grows.

    Parameters
    ----------
    rng : OperatingRange
        The modified PD's sweep.
    setpoints, sse : array_like, shape (k,)
        Set-points (m) of the step responses and their steady-state errors (m); NaN for
        runs that did not levitate.
    pd_high : float
        The level (m) it must hold beyond: the paper's 1.4 mm.
    """
    above = Check(
        "modified-PD upper limit",
        rng.high * 1e3,
        "mm",
        f"upper > {pd_high * 1e3:g} mm",
        not rng.empty and rng.high > pd_high + 1e-12,
    )
    grows = check_increasing(
        "growth of |steady-state error| with set-point", setpoints, np.abs(sse), SSE_FLOOR
    )
    return Claim(
        "mpd-range",
        STATEMENTS["mpd-range"],
        f"modified-PD range {rng.describe()}; |e_ss| rise {_fmt(grows.value)} mm",
        (above, grows),
        extra={"range": rng.to_dict()},
    )


def tdc_range(rng: OperatingRange, paper_low: float = 1.0e-3, paper_high: float = 2.0e-3) -> Claim:
    """Claim 3: TDC holds all of [1, 2] mm, and its range ends near 1 and 2 mm.

    The ends pass within :data:`EDGE_TOL`. A range wider than the paper's fails the edge
    checks (the paper ties the limits to the Hall sensor's linear range).
    """
    checks = (
        check_holds("TDC holds at 1-2 mm", rng, paper_low, paper_high),
        check_edge("TDC lower limit", rng, paper_low, upper=False),
        check_edge("TDC upper limit", rng, paper_high, upper=True),
    )
    return Claim(
        "tdc-range",
        STATEMENTS["tdc-range"],
        f"TDC range {rng.describe()}",
        checks,
        extra={"range": rng.to_dict()},
    )


@dataclass(frozen=True)
class Recovery:
    """How a run came back after a disturbance.

    Attributes
    ----------
    outcome : str
        The run's outcome (``levitating``, ``hit_solenoid``, ``fell``, ...).
    deviation : float
        The largest |z - z_before| over the final window of the run, m, where z_before
        is the position before the disturbance.
    iae : float
        Integral of |z - z_before| from the disturbance to the end, m*s.
    aloft : bool
        Before the disturbance the magnet was off both stops (neither on its support nor
        against the solenoid), so there was a levitating position to come back to.
    """

    outcome: str
    deviation: float
    iae: float
    aloft: bool = True

    @property
    def levitating(self) -> bool:
        """The outcome is ``levitating``."""
        return self.outcome == "levitating"

    def back(self, band: float) -> bool:
        """Aloft before, and within ``band`` (m) of that position over the final window."""
        return bool(self.aloft and np.isfinite(self.deviation) and self.deviation <= band)

    def rejected(self, band: float) -> bool:
        """Levitating and :meth:`back` by the end."""
        return self.levitating and self.back(band)

    def describe(self) -> str:
        """The outcome (if not levitating) and the final deviation, in words."""
        if not self.aloft:
            return f"{self.outcome}, not levitating before the disturbance"
        dev = f"final |z - z_before| {_fmt(self.deviation * 1e3)} mm"
        return dev if self.levitating else f"{self.outcome}, {dev}"


#: The band (m) a run must be back inside, at the end, to have rejected a disturbance.
REJECT_BAND = 0.1e-3


def disturbance(tdc: Recovery, mpd: Recovery, band: float = REJECT_BAND) -> Claim:
    """Claim 4: TDC rejects the disturbance and the modified PD does not.

    A run *rejects* it when its outcome is ``levitating`` and, over the final window, it
    stays within ``band`` m of where it was before the disturbance. TDC's check is
    partial when it is back within the band by the end but touched a stop or sat at a
    limit on the way (its outcome is not ``levitating``).
    """
    crit = f"levitating and final |z - z_before| <= {band * 1e3:g} mm"
    checks = (
        Check(
            "TDC after the disturbance",
            tdc.deviation * 1e3,
            "mm",
            crit + " (partly: back, but touched a stop or a limit)",
            tdc.rejected(band),
            tdc.back(band),
        ),
        Check(
            "modified PD after the disturbance",
            mpd.deviation * 1e3,
            "mm",
            f"not ({crit})",
            not mpd.rejected(band),
        ),
    )
    return Claim(
        "disturbance",
        STATEMENTS["disturbance"],
        f"TDC {tdc.describe()}; modified PD {mpd.describe()}",
        checks,
    )


@dataclass(frozen=True)
class Load:
    """What an added mass did to one controller's run (claim 5).

    Attributes
    ----------
    levitating : bool
        The loaded run still levitates at the end.
    shift : float
        How far the mass moved the steady position, m.
    tracking_error : float
        The loaded run's final |x_m - z| from the reference model, m.
    """

    levitating: bool
    shift: float
    tracking_error: float


def added_mass(cases: dict[str, tuple[Load, Load]], band: float = SSE_FLOOR) -> Claim:
    """Claim 5: the mass leaves the modified PD off its steady state; TDC follows its model.

    Parameters
    ----------
    cases : dict of str to (Load, Load)
        Per case (e.g. ``"from the start"``, ``"step at 5 s"``): the (modified PD, TDC)
        results.
    band : float
        The error (m) that separates "follows" from "keeps a steady-state error".

    Notes
    -----
    Per case, two checks: the modified PD's |shift| > ``band`` while it still levitates
    (partial if it fell instead: it did not compensate, but lost levitation, which the
    paper does not report); and TDC's |x_m - z| <= ``band`` while levitating.
    """
    b = band * 1e3
    checks = []
    parts = []
    for case, (mpd, tdc) in cases.items():
        shifted = np.isfinite(mpd.shift) and abs(mpd.shift) > band
        checks.append(
            Check(
                f"modified-PD |shift of steady state| ({case})",
                abs(mpd.shift) * 1e3,
                "mm",
                f"> {b:g} mm while levitating (partly: lost levitation)",
                shifted and mpd.levitating,
                not mpd.levitating,
            )
        )
        checks.append(
            Check(
                f"TDC |x_m - z| ({case})",
                tdc.tracking_error * 1e3,
                "mm",
                f"<= {b:g} mm while levitating",
                tdc.levitating and tdc.tracking_error <= band,
            )
        )
        parts.append(
            f"{case}: modified PD shift {_fmt(mpd.shift * 1e3)} mm"
            f"{'' if mpd.levitating else ' (lost)'}, TDC |x_m - z| "
            f"{_fmt(tdc.tracking_error * 1e3)} mm{'' if tdc.levitating else ' (lost)'}"
        )
    return Claim("added-mass", STATEMENTS["added-mass"], "; ".join(parts), tuple(checks))


#: The relative difference between the two force laws above which they "differ".
FORCE_DIFF = 0.10


def force_theory_vs_exp(theory, experiment) -> Claim:
    """Claim 6: the largest relative difference of eq. (2) and eq. (3) exceeds :data:`FORCE_DIFF`.

    Parameters
    ----------
    theory, experiment : array_like, shape (n,)
        The two forces in N on the same gaps (Fig. 5).
    """
    th = finite_array("theory", theory, (None,))
    ex = finite_array("experiment", experiment, (th.size,))
    scale = np.maximum(np.abs(ex), 1e-12)
    diff = float(np.max(np.abs(th - ex) / scale))
    c = Check(
        "largest |F_theory - F_exp| / |F_exp| over the gaps of Fig. 5",
        diff,
        "",
        f"> {FORCE_DIFF:g}",
        diff > FORCE_DIFF,
    )
    return Claim(
        "force-theory-vs-exp",
        STATEMENTS["force-theory-vs-exp"],
        f"largest relative difference {diff:.2f}",
        (c,),
    )
