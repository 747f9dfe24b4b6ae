"""The reproduction report: what ``maglev reproduce`` writes, assembled from a Reproduction.

:func:`write_report` writes, into one folder::

    report.html  report.md  claims.json
    figures/<name>.png  figures/<name>.csv     (section 4 and the sensitivity study)
    forces/...                                 (section 2's figures, PNG + CSV)

The document opens with a first screen a newcomer reads in a minute (what the paper
claims, what the simulation reproduces under which reading of eq. 20, the story of that
equation, what the rig's assumptions change), then the tables and figures. Every text is
plain: no markup, no code names where a person is meant. No physics here: the numbers and
verdicts come from :mod:`maglevkit.experiments`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from maglevkit import __version__
from maglevkit.atomic import write_text
from maglevkit.experiments import claims as C
from maglevkit.experiments.paper import (
    ALL_CONTROLLERS,
    LABELS,
    REPORT_BANDS,
    TDC_READINGS,
    design,
)
from maglevkit.experiments.sensitivity import VARIANTS
from maglevkit.report import figures as F
from maglevkit.report.html import Document, FigureRef, Section, Table, write_html
from maglevkit.report.markdown import table_markdown, write_markdown
from maglevkit.report.section2_plots import write_section2
from maglevkit.report.tables import gains_table, metrics_rows, metrics_table, num, rig_table

#: The version tag of claims.json's layout.
SCHEMA = "maglevkit.claims/2"

#: The figure numbers of the paper, per controller's step responses.
STEP_FIGURES = {"pd": "Fig. 10a", "mpd": "Fig. 10b", "tdc": "Fig. 11", "tdc-obs-rate": "Fig. 11"}


@dataclass(frozen=True)
class RunInfo:
    """How the reproduction was run, for the report's header and claims.json.

    Attributes
    ----------
    command : str
        The command line, e.g. ``"maglev reproduce --quick"``.
    rig : str or None
        The nominal rig file, or None for the paper's rig.
    plant_rig : str or None
        The true plant's rig file, or None when the plant is the nominal rig.
    quick : bool
    elapsed : float
        Computing time, s.
    """

    command: str
    rig: str | None
    plant_rig: str | None
    quick: bool
    elapsed: float

    @property
    def rig_words(self) -> str:
        """The rigs in words: ``"the paper's rig"``, or the files."""
        nominal = f"the rig of {self.rig}" if self.rig else "the paper's rig"
        if self.plant_rig is None:
            return nominal
        return f"controllers designed on {nominal}, run on the plant of {self.plant_rig}"


# --------------------------------------------------------------------------------------
# Words
# --------------------------------------------------------------------------------------


def _label(claim) -> str:
    """The claim's name in tables: its id, marked when it is only a design check."""
    return claim.id + (" (design check)" if claim.kind == C.DESIGN_CONSISTENCY else "")


def _reading(claim) -> str:
    return claim.reading or "any"


def evidence_under(claims, controller: str) -> list:
    """The evidence claims a reader gets under one reading: those not about TDC, and the
    TDC claims judged on ``controller``."""
    return [
        c for c in claims if c.kind == C.EVIDENCE and c.controller in ("", controller)
    ]


def _counts(claims) -> str:
    counts = C.verdict_counts(claims)
    return ", ".join(f"{n} {v}" for v, n in counts.items() if n or v != C.NOT_JUDGED)


def verdict_summary(repro) -> list[str]:
    """The verdicts in a few sentences: per reading, the design check, the favoured reading."""
    lines = []
    for controller, reading in TDC_READINGS.items():
        ev = evidence_under(repro.claims, controller)
        lines.append(f"Evidence ({len(ev)} claims) under the {reading}: {_counts(ev)}.")
    design_checks = [c for c in repro.claims if c.kind == C.DESIGN_CONSISTENCY]
    lines += [
        f"{c.id} is a design-consistency check, not evidence (the gains are designed for "
        f"it): {c.verdict}."
        for c in design_checks
    ]
    lines.append(favoured_sentence(repro))
    return lines


def favoured_sentence(repro) -> str:
    """Which reading the evidence favours, and why, from :attr:`Reproduction.readings`."""
    consistent = repro.readings["consistent"]
    favoured = repro.readings["favoured"]
    if favoured is None:
        both = all(consistent.values())
        return (
            "Neither reading is favoured: under "
            + ("both" if both else "neither")
            + " TDC holds 1 to 2 mm and follows its reference model with the added mass "
            "(the paper's Figs. 11 and 13)."
        )
    other = [TDC_READINGS[n] for n in consistent if n != favoured]
    return (
        f"The evidence favours the {TDC_READINGS[favoured]}: under it TDC holds every "
        "set-point of 1 to 2 mm and follows its reference model with the added mass, as the "
        f"paper's Figs. 11 and 13 show; under the {', '.join(other)} it does not, so those "
        "figures cannot come from it."
    )


def readings_sentence(repro) -> str:
    """One sentence on why the two readings of eq. (20) differ, with the literal loop's margins."""
    loop = design(repro.nominal, repro.plan.specs, repro.plan.fixed).loops["tdc"]
    m = loop.margins
    return (
        "Why the readings differ: the literal eq. (20) estimates the acceleration as the "
        "reference model's acceleration at the observer's state, which does not respond to the "
        "coil command, so the time-delay estimate turns TDC into a slow integrator whose linear "
        f"loop is stable only for a true input gain between {m.gain_lower:.3g} and "
        f"{m.gain_upper:.3g} times the design's (phase margin {m.phase:.2g} deg); the 1 kHz "
        "difference of x̂_b keeps the observer's innovation, so it sees what the command does "
        "and cancels the unknown dynamics as the paper describes."
    )


def reproduced_words(repro) -> str:
    """Which claims reproduce, partly or not, and under which reading, in sentences."""
    by: dict[str, list[str]] = {}
    for claim_id in C.CLAIM_IDS:
        judged = [c for c in repro.claims if c.id == claim_id and c.kind == C.EVIDENCE]
        verdicts = {c.reading: c.verdict for c in judged}
        if not judged:
            continue
        if len(set(verdicts.values())) == 1:
            either = " (either reading of eq. 20)" if judged[0].reading else ""
            by.setdefault(judged[0].verdict, []).append(C.TITLES[claim_id] + either)
        else:
            for reading, verdict in verdicts.items():
                by.setdefault(verdict, []).append(f"{C.TITLES[claim_id]} (under the {reading})")
    lead = {
        C.REPRODUCED: "Reproduced",
        C.PARTLY: "Partly reproduced (the paper's statement holds, not its numbers)",
        C.NOT_REPRODUCED: "Not reproduced",
        C.NOT_JUDGED: "Not judged with this run's data",
    }
    return " ".join(f"{lead[v]}: {'; '.join(by[v])}." for v in C.VERDICTS if v in by)


def first_screen(repro) -> tuple[tuple[str, str], ...]:
    """What a newcomer reads first, in order (module docstring): (heading, paragraph) pairs."""
    s = repro.sweeps
    lit, rate = tuple(TDC_READINGS)
    paper = (
        "A magnet hangs under an air-core coil, a Hall sensor reads "
        "its position, and a computer closes the loop at 1 kHz. The paper says a plain PD "
        "controller settles in 0.16 s but works only from 1 to about 1.4 mm; a "
        "model-following PD is stable beyond that with a growing steady-state error; Time "
        "Delay Control (TDC) with a reduced-order observer works from 1 to 2 mm, rejects a "
        "3 mm impulse and follows its reference model with 2.2 g added; and the theoretical "
        "force law differs from the measured one."
    )
    ranges = "; ".join(f"{LABELS[n]} {s[n].range.describe()}" for n in ("pd", "mpd", lit, rate))
    design_checks = [c for c in repro.claims if c.kind == C.DESIGN_CONSISTENCY]
    reproduces = (
        "Each claim is judged on the simulated rig by a rule "
        "stated before the run; a set-point counts as held only when the magnet ends within "
        f"±{repro.plan.hold.band * 1e3:g} mm of it, as a positioning stage needs. "
        + reproduced_words(repro)
        + "".join(
            f" {C.TITLES[c.id]} is {c.verdict}, but that only checks the design: the gains "
            "were designed for it."
            for c in design_checks
        )
        + f" Operating ranges: {ranges}."
    )
    def holds(name: str) -> str:
        rng = s[name].range
        return "no set-point" if rng.empty else rng.describe()

    story = (
        "TDC needs the magnet's acceleration a moment ago. The paper's "
        "observer gives a velocity estimate x̂_b, and eq. (20) as printed gives, as the "
        "acceleration, the reference model's own acceleration at that estimate. Read "
        f"literally, TDC holds {holds(lit)} here, and with 2.2 g added it "
        f"{'follows' if _tdc_follows(repro, lit) else 'does not follow'} its model. A C "
        "program running at 1 kHz would more naturally take the change of x̂_b over one "
        f"sample; read that way, TDC holds {holds(rate)} and with 2.2 g it "
        f"{'follows' if _tdc_follows(repro, rate) else 'does not follow'} its model. "
        + favoured_sentence(repro)
    )
    return (
        ("What the paper claims", paper),
        ("What the simulation reproduces", reproduces),
        ("The story of eq. (20)", story),
        ("What the rig's assumptions change", ladder_words(repro)),
    )


def _tdc_follows(repro, controller: str) -> bool:
    for c in repro.claims:
        if c.id == "added-mass" and c.controller == controller:
            return all(k.passed for k in c.checks if k.subject == "tdc")
    return False


def _grouped(values: dict[str, str]) -> list[tuple[str, list[str]]]:
    """``{name: value}`` as ``(value, names)`` pairs, the most common value first."""
    groups: dict[str, list[str]] = {}
    for name, value in values.items():
        groups.setdefault(value, []).append(name)
    return sorted(groups.items(), key=lambda kv: -len(kv[1]))


def ladder_words(repro) -> str:
    """What the rig's assumptions change: the sensitivity ladder in words.

    Per claim, the verdict on most rungs and the rungs that differ; then each controller's
    operating range under the model errors.
    """
    rows = repro.sensitivity
    if not rows:
        return "No sensitivity rungs were run."
    named = [(c.key, _short_key(c.key)) for c in repro.claims if c.key in rows[0].claims]
    fixed, moving = [], []
    for key, name in named:
        groups = _grouped({r.variant.name: r.claims[key].verdict for r in rows})
        if len(groups) == 1:
            fixed.append(f"{name} {groups[0][0]}")
        else:
            others = "; ".join(f"{v} with {', '.join(names)}" for v, names in groups[1:])
            moving.append(f"{name} is {groups[0][0]}, but {others}")
    errors = [r for r in rows if r.variant.design_on_base]
    instruments = [r.variant.name for r in rows if not r.variant.design_on_base]
    text = f"The experiments were rerun on {len(rows)} variants of the rig: "
    text += f"{len(instruments)} that change the instruments or timing ({', '.join(instruments)})"
    if errors:
        text += (
            f" and {len(errors)} model error{'s' * (len(errors) > 1)} the controllers do not "
            "know of "
            f"({', '.join(r.variant.name for r in errors)}). "
        )
    else:
        text += (
            ". No model-error rung was run (the full ladder has "
            f"{len(VARIANTS)} rungs, {sum(v.design_on_base for v in VARIANTS)} of them model "
            "errors), so this run does not show what a wrong model changes. "
        )
    if fixed:
        text += "The same verdict on every rung: " + "; ".join(fixed) + ". "
    if moving:
        text += "Where the rungs differ: " + "; ".join(moving) + ". "
    if errors:
        parts = []
        for n in ("pd", "mpd", *TDC_READINGS):
            groups = _grouped({r.variant.name: r.sweeps[n].range.describe() for r in errors})
            if len(groups) == 1:
                parts.append(f"{LABELS[n]} {groups[0][0]}")
            else:
                parts.append(
                    f"{LABELS[n]} "
                    + ", ".join(f"{rng} ({', '.join(names)})" for rng, names in groups)
                )
        text += "Operating ranges under the model errors: " + "; ".join(parts) + "."
    return text.strip()


# --------------------------------------------------------------------------------------
# Tables
# --------------------------------------------------------------------------------------


def claims_table(claims) -> Table:
    """One row per claim and reading: the paper's statement, the simulation, the verdict."""
    return Table(
        ("claim", "TDC reading", "the paper says", "the simulation gives", "verdict"),
        tuple((_label(c), _reading(c), c.statement, c.simulated, c.verdict) for c in claims),
        "Each TDC claim is judged under both readings of eq. (20), side by side",
    )


def summary_table(claims) -> Table:
    """The claims table as the terminal prints it: claim, reading, simulated, verdict."""
    return Table(
        ("claim", "TDC reading", "simulated", "verdict"),
        tuple((_label(c), _reading(c), c.simulated, c.verdict) for c in claims),
    )


def summary_text(repro) -> str:
    """What the terminal prints: the summary table, why the readings differ, the verdicts."""
    return "\n\n".join(
        (
            table_markdown(summary_table(repro.claims)),
            readings_sentence(repro),
            "\n".join(verdict_summary(repro)),
        )
    )


def checks_table(claims) -> Table:
    """One row per check of every claim: the number next to its criterion, role and status."""
    rows = []
    for c in claims:
        for k in c.checks:
            value = "n/a" if not np.isfinite(k.value) else f"{k.value:.4g} {k.unit}".strip()
            status = k.status + (f": {k.note}" if k.note else "")
            rows.append((_short_key(c.key), k.role, k.name, value, k.criterion, status))
    return Table(
        ("claim", "role", "check", "simulated", "criterion", "status"),
        tuple(rows),
        "The verdict rule: every check passes, reproduced; every statement check passes but "
        "a number or detail fails, partly; a statement check fails, not reproduced; a check "
        "that cannot be judged otherwise, not judged",
    )


def not_judged(claims) -> list[str]:
    """Every check that could not be judged, as ``"claim: check (why)"``."""
    return [
        f"{_short_key(c.key)}: {k.name} ({k.note})"
        for c in claims
        for k in c.checks
        if k.status == C.NOT_JUDGED
    ]


def appendix_table(alternatives) -> Table:
    """The TDC claims judged on the appendix's TDC variants."""
    rows = tuple(
        (LABELS[name], c.id, c.simulated, c.verdict)
        for name, judged in alternatives.items()
        for c in judged
    )
    return Table(
        ("TDC variant", "claim", "simulated", "verdict"),
        rows,
        "The TDC claims judged by the same rules on the filtered finite difference of the "
        "reading (not a reading of eq. 20; not part of the verdicts above)",
    )


def bands_table(sweeps) -> Table:
    """Each controller's operating range under the stability rule alone and each band."""
    header = ("controller", "stable only", *(f"±{b * 1e3:g} mm" for b in REPORT_BANDS))
    rows = tuple(
        (LABELS[n], s.stable_range.describe(), *(s.range_at(b).describe() for b in REPORT_BANDS))
        for n, s in sweeps.items()
    )
    return Table(header, rows, "The operating range as the tracking band changes")


def range_table(repro) -> Table:
    """Per controller: the operating range, the stable range, and the set-points by status."""
    rows = []
    for name, s in repro.sweeps.items():
        held = s.held
        off = s.stable & ~held
        gone = ~s.stable

        def mm(mask, sp=s.setpoints) -> str:
            return ", ".join(f"{x * 1e3:g}" for x in sp[mask]) or "none"

        lost = (
            ", ".join(
                f"{x * 1e3:g} ({C.outcome_words(o)})"
                for x, o, bad in zip(s.setpoints, s.outcome, gone, strict=True)
                if bad
            )
            or "none"
        )
        rows.append(
            (LABELS[name], s.range.describe(), s.stable_range.describe(), mm(held), mm(off), lost)
        )
    return Table(
        (
            "controller",
            "operating range",
            "stable range",
            "held (mm)",
            "stable, off target (mm)",
            "not stable (mm, outcome)",
        ),
        tuple(rows),
    )


def sensitivity_ranges_table(rows) -> Table:
    """One row per rung: its assumptions and each controller's operating range."""
    header = ("rung", "assumptions", *(LABELS[c] for c in ALL_CONTROLLERS))
    body = tuple(
        (
            r.variant.name,
            r.variant.description,
            *(r.sweeps[c].range.describe() for c in ALL_CONTROLLERS),
        )
        for r in rows
    )
    return Table(header, body, "Operating ranges on each rung of the ladder")


#: Short names of the readings for narrow table columns.
SHORT_READINGS = {"tdc": "literal", "tdc-obs-rate": "x̂_b difference"}


def _short_key(key: str) -> str:
    for controller, short in SHORT_READINGS.items():
        key = key.replace(f"({controller})", f"({short})")
    return key


def sensitivity_verdicts_table(rows) -> Table:
    """One row per rung: the verdict of each closed-loop claim (both TDC readings)."""
    keys = tuple(rows[0].claims) if rows else ()
    body = tuple((r.variant.name, *(r.claims[k].verdict for k in keys)) for r in rows)
    return Table(
        ("rung", *(_short_key(k) for k in keys)), body, "Verdicts on each rung of the ladder"
    )


def event_table(repro) -> Table:
    """Figs. 12-13 in numbers."""
    rows = []
    for (c, kind), d in repro.disturbances.items():
        r = d.recovery
        rows.append(
            (
                f"Fig. 12 ({kind})",
                LABELS[c],
                C.outcome_words(str(d.traj.outcome[0])),
                f"{r.describe()}; IAE after = {num(r.iae * 1e3)} mm s",
            )
        )
    for (c, kind), lr in repro.loads.items():
        ld = lr.load
        rows.append(
            (
                f"Fig. 13 ({kind})",
                LABELS[c],
                C.outcome_words(str(lr.traj.outcome[-1])),
                f"shift of steady state = {num(ld.shift * 1e3)} mm, "
                f"|x_m - z| = {num(ld.tracking_error * 1e3)} mm",
            )
        )
    return Table(("figure", "controller", "outcome", "result"), tuple(rows))


def _mm(x: float) -> str:
    return f"{x * 1e3:g} mm"


def all_metrics(repro) -> Table:
    """The metrics of every run of the report."""
    rows = []
    for name, s in repro.steps.items():
        rows += metrics_rows(
            STEP_FIGURES.get(name, "Fig. 11 (appendix)"),
            LABELS[name],
            [_mm(x) for x in s.setpoints],
            s.traj,
            s.settling_step_info,
        )
    for (c, kind), d in repro.disturbances.items():
        rows += metrics_rows(f"Fig. 12 ({kind})", LABELS[c], ["disturbed"], d.traj)
    for (c, kind), lr in repro.loads.items():
        labels = ["no mass", "mass"] if len(lr.traj) == 2 else ["mass step"]
        rows += metrics_rows(f"Fig. 13 ({kind})", LABELS[c], labels, lr.traj)
    return metrics_table(
        rows,
        "Metrics of every run, from the set-point step (control start); the python-control "
        "column is that library's settling time on the same samples, a cross-check",
    )


# --------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------

#: Samples per run a report figure draws and its CSV holds: about one per pixel column of
#: the figure (800 px wide at 100 dpi), so the folder stays a few MB.
REPORT_POINTS = 1000


class FigureSet:
    """The section-4 figures (PNG + CSV) of a reproduction, written into ``folder`` group by
    group, each as soon as its data is whole: :meth:`add` takes a part of the experiments
    as :func:`~maglevkit.experiments.reproduction.reproduce` hands it over (its ``ready``),
    :meth:`finish` draws the rest from the whole :class:`Reproduction`. Refs are relative
    to ``root``.

    The trajectories are drawn (and their CSV written) at about :data:`REPORT_POINTS`
    samples per run, every sample kept just after a disturbance
    (:func:`~maglevkit.report.figures.plot_samples`); ``maglev simulate``'s trajectory files
    (CSV, NPZ, MAT) keep every sample.
    """

    #: The groups of figures, in the report's order.
    GROUPS = ("steps", "signals", "range", "disturbance", "mass", "sensitivity")

    def __init__(self, folder: Path, root: Path, rig, plan) -> None:
        self.folder, self.root, self.rig, self.plan = Path(folder), Path(root), rig, plan
        self._refs: dict[str, list[FigureRef]] = {}
        self._forces: list[FigureRef] | None = None

    def add(self, part: str, value) -> None:
        """Draw the figures of one part: ``"steps"`` (the step responses by controller),
        ``"sweeps"`` (the operating ranges), ``"events"`` (the disturbance and load runs,
        as a pair of dicts) or ``"section2"`` (section 2's data, drawn into ``root /
        "forces"``: :func:`section2_figures`)."""
        if part == "section2":
            self._forces = section2_figures(value, self.root / "forces", self.root)
        elif part == "steps":
            self._refs["steps"] = [self._step(name, s) for name, s in value.items()]
        elif part == "sweeps":
            self._refs["range"] = [self._range(value)]
        elif part == "events":
            self._refs["disturbance"] = self._disturbances(value[0])
            self._refs["mass"] = self._loads(value[1])
        else:
            raise ValueError(f"part must be steps, sweeps, events or section2; got {part!r}")

    def forces(self, data) -> list[FigureRef]:
        """Section 2's figure refs: those :meth:`add` drew, else drawn now from ``data``."""
        if self._forces is None:
            self.add("section2", data)
        return self._forces

    def finish(self, repro) -> dict[str, list[FigureRef]]:
        """Draw every group not drawn yet from ``repro``; the refs by group
        (:data:`GROUPS`)."""
        for part, group in (("steps", "steps"), ("sweeps", "range"), ("events", "mass")):
            if group not in self._refs:
                self.add(part, {"steps": repro.steps, "sweeps": repro.sweeps,
                                "events": (repro.disturbances, repro.loads)}[part])
        self._refs["signals"] = self._signals(repro)
        self._refs["sensitivity"] = [self._sensitivity(repro.sensitivity, repro.sweeps)]
        return {group: self._refs[group] for group in self.GROUPS}

    def _put(self, name: str, panels, caption: str, data=None) -> FigureRef:
        png, csv = F.write_figure(self.folder / f"{name}.png", panels, data=data)
        return FigureRef(
            png.relative_to(self.root).as_posix(), caption,
            csv.relative_to(self.root).as_posix(),
        )

    def _step(self, name: str, s) -> FigureRef:
        runs = F.split_runs(s.traj, [_mm(x) for x in s.setpoints])
        keep = F.plot_samples(s.traj.time, REPORT_POINTS)
        title = f"{STEP_FIGURES.get(name, 'Fig. 11 (appendix)')}: {LABELS[name]} step responses"
        return self._put(
            f"steps-{name}",
            F.trajectory_panels(title, runs, keep=keep),
            f"{title}: the true position, the Hall reading the controller regulates and "
            "the reference it follows; the tracking error where the law follows a "
            "reference model; the coil current",
        )

    def _signals(self, repro) -> list[FigureRef]:
        refs = [
            self._put(
                "calibration",
                F.calibration_panels(repro.calibration),
                "The Hall sensor's calibration: the position the controller reads against the "
                "true one, with the coil off and with the current that holds the magnet "
                "there; the calibration span shaded",
            )
        ]
        estimates = [(LABELS[n], e) for n, e in repro.estimates.items()]
        if estimates:
            time = estimates[0][1].time
            start = repro.rig.control_start
            window = np.flatnonzero((time >= start - 0.05) & (time <= start + 0.6))
            target = _mm(float(repro.estimate_run(next(iter(repro.estimates))).r[0, -1]))
            refs.append(
                self._put(
                    "observer",
                    F.observer_panels(estimates, keep=window),
                    "The observer's estimates against the truth over the first 0.6 s of the "
                    f"Fig. 11 step to {target}: "
                    "the velocity estimate x̂_b, and the acceleration each reading of eq. (20) "
                    "feeds to TDC",
                )
            )
        return refs

    def _range(self, sweeps) -> FigureRef:
        rows = [(LABELS[n], s.setpoints, s.held) for n, s in sweeps.items()]
        errors = [
            (LABELS[n], s.setpoints, np.where(s.stable, s.steady_state_error, np.nan))
            for n, s in sweeps.items()
        ]
        band = self.plan.hold.band
        return self._put(
            "operating-range",
            [
                F.range_panel(f"set-points held (tracking band ±{band * 1e3:g} mm)", rows),
                F.error_panel("steady-state error where the run is stable", errors, band),
            ],
            "Set-points held (circles) and not held (crosses) per controller, with the ends "
            "of the sweep marked; the steady-state error of every stable run, with the "
            "tracking band shaded",
            sweep_columns(sweeps),
        )

    def _disturbances(self, disturbances) -> list[FigureRef]:
        kinds = {
            "spike": "3 mm one-sample spike on the measurement (paper's reading)",
            "impulse": "force impulse (alternative reading)",
        }
        refs = []
        for kind, what in kinds.items():
            runs = [(LABELS[c], d.traj) for (c, k), d in disturbances.items() if k == kind]
            title = f"Fig. 12: {what}"
            keep = F.plot_samples(runs[0][1].time, REPORT_POINTS, events=(self.plan.event_time,))
            refs.append(
                self._put(
                    f"disturbance-{kind}",
                    F.trajectory_panels(title, runs, keep=keep),
                    f"{title}, at {self.plan.event_time:g} s",
                )
            )
        return refs

    def _loads(self, loads) -> list[FigureRef]:
        cases = {"start": "added mass from the start", "step": "added mass as a step"}
        refs = []
        for kind, what in cases.items():
            runs = [
                (LABELS[c], r.traj[len(r.traj) - 1]) for (c, k), r in loads.items() if k == kind
            ]
            title = f"Fig. 13: {what} ({self.plan.added_mass * 1e3:g} g)"
            keep = F.plot_samples(runs[0][1].time, REPORT_POINTS)
            refs.append(
                self._put(f"mass-{kind}", F.trajectory_panels(title, runs, keep=keep), title)
            )
        return refs

    def _sensitivity(self, rows, sweeps) -> FigureRef:
        panels = [
            F.range_panel(
                f"{LABELS[name]} under each assumption",
                [
                    (row.variant.name, row.sweeps[name].setpoints, row.sweeps[name].held)
                    for row in rows
                ],
            )
            for name in sweeps
        ]
        return self._put(
            "sensitivity",
            panels,
            "Set-points held under each rung of the assumption ladder, per controller",
            {
                "setpoint": (next(iter(sweeps.values())).setpoints, "mm"),
                **{
                    f"held_{row.variant.name}_{name}": (row.sweeps[name].held.astype(float), "1")
                    for row in rows
                    for name in row.sweeps
                },
            },
        )


def sweep_columns(sweeps) -> dict:
    """The operating-range figure's CSV: per set-point, each controller's true final
    position and whether the run was stable and held (1 or 0)."""
    first = next(iter(sweeps.values()))
    columns = {"setpoint": (first.setpoints, "mm")}
    for name, s in sweeps.items():
        columns[f"final_{name}"] = (s.final_value, "mm")
        columns[f"stable_{name}"] = (s.stable.astype(float), "1")
        columns[f"held_{name}"] = (s.held.astype(float), "1")
    return columns


def section2_figures(data: dict, folder: Path, root: Path) -> list[FigureRef]:
    """Write section 2's figures (PNG + CSV) into ``folder``; refs relative to ``root``.

    ``data`` is :attr:`Reproduction.section2`; the drawing is
    :func:`maglevkit.report.section2_plots.write_section2`, as ``maglev forces`` does it.
    """
    return [
        FigureRef(
            Path(png).relative_to(root).as_posix(),
            title,
            Path(csv).relative_to(root).as_posix(),
        )
        for title, png, csv in write_section2(data, folder)
    ]


# --------------------------------------------------------------------------------------
# The document and claims.json
# --------------------------------------------------------------------------------------


def build_document(
    repro, figures: dict[str, list[FigureRef]], forces: list[FigureRef], info: RunInfo
) -> Document:
    """The report: the first screen, the claims, each experiment, the ladder, the appendix."""
    plan = repro.plan
    skipped = not_judged(repro.claims)
    return Document(
        "Reproducing a single-DOF magnetic levitation paper in simulation",
        (
            "A Single DOF Magnetic Levitation System using Time Delay Control and "
            "Reduced-Order Observer: every experiment of its section 4 rerun on a simulated "
            "rig, and each claim judged from the simulated data by a rule stated in advance.",
            f"Generated by {info.command} (maglevkit {__version__}) in {info.elapsed:.1f} s, "
            f"on {info.rig_words}.",
        ),
        (
            Section("In one minute"),
            *(Section(title, (text,), level=3) for title, text in first_screen(repro)),
            Section(
                "The claims",
                (readings_sentence(repro),),
                (claims_table(repro.claims),),
            ),
            Section(
                "How each verdict was reached",
                (
                    "Every check, with the simulated number beside its criterion. Checks this "
                    "run could not judge: " + ("; ".join(skipped) if skipped else "none") + ".",
                ),
                (checks_table(repro.claims),),
            ),
            Section(
                "Operating range",
                (
                    f"A set-point is held when the run is {plan.hold.describe()}. The ±"
                    f"{plan.hold.band * 1e3:g} mm band is a tenth of the paper's 1 mm travel "
                    "(maglevkit's reproduction notes give the reasons); the table below shows "
                    "how each range moves with the band. A range that reaches the end of the sweep "
                    "reads ≤ or ≥: the real edge lies beyond it.",
                ),
                (bands_table(repro.sweeps), range_table(repro)),
                tuple(figures["range"]),
            ),
            Section("Step responses (Figs. 10a, 10b, 11)", (), (), tuple(figures["steps"])),
            Section(
                "What the controller sees",
                (
                    "The controller never sees the true position: it regulates the Hall "
                    "sensor's reading, calibrated by a straight line over the calibration span, "
                    "and TDC works from the observer's estimates.",
                ),
                (),
                tuple(figures["signals"]),
            ),
            Section(
                "Disturbance (Fig. 12) and added mass (Fig. 13)",
                (),
                (event_table(repro),),
                tuple(figures["disturbance"] + figures["mass"]),
            ),
            Section(
                "Sensitivity and model error: which assumptions make each claim hold",
                (
                    "The experiments rerun on each rung of the ladder, from ideal "
                    "instruments to the full rig, then under model errors. On a model-error "
                    "rung the changed rig is the true plant, and the "
                    "controllers keep everything they were set up with on the nominal rig: "
                    "gains, operating current, volts per ampere and sensor calibration.",
                ),
                (sensitivity_ranges_table(repro.sensitivity),
                 sensitivity_verdicts_table(repro.sensitivity)),
                tuple(figures["sensitivity"]),
            ),
            Section(
                "Appendix: TDC on a filtered finite difference",
                (),
                (appendix_table(repro.alternatives),),
            ),
            Section("Appendix: metrics of every run", (), (all_metrics(repro),)),
            Section("Appendix: section 2, the forces (Figs. 2-5)", (), (), tuple(forces)),
            Section(
                "Appendix: parameters used",
                (),
                (
                    Table(("choice", "value"), tuple(plan.to_rows()), "Experiment plan"),
                    gains_table(design(repro.nominal, plan.specs, plan.fixed), LABELS),
                    rig_table(repro.rig, "The rig the runs were simulated on"),
                ),
            ),
        ),
    )


def claims_json(repro, info: RunInfo) -> dict:
    """claims.json (layout in ``docs/reproduction.md``)."""
    plan = repro.plan
    per_reading = {
        reading: C.verdict_counts(evidence_under(repro.claims, controller))
        for controller, reading in TDC_READINGS.items()
    }
    per_reading["design-consistency"] = C.verdict_counts(
        [c for c in repro.claims if c.kind == C.DESIGN_CONSISTENCY]
    )
    return {
        "schema": SCHEMA,
        "maglevkit_version": __version__,
        "quick": info.quick,
        "rig": info.rig or "paper",
        "plant_rig": info.plant_rig,
        "elapsed_s": round(info.elapsed, 2),
        "hold_rule": plan.hold.describe(),
        "hold_band_mm": round(plan.hold.band * 1e3, 6),
        "report_bands_mm": [round(b * 1e3, 6) for b in REPORT_BANDS],
        "design_specs": {} if plan.specs is None else plan.specs.changed(),
        "claims": [c.to_dict() | {"tolerance": c.tolerance} for c in repro.claims],
        "verdict_counts": per_reading,
        "not_judged": not_judged(repro.claims),
        "tdc_readings": {
            "readings": {
                controller: {
                    "reading": reading,
                    "consistent_with_figures": repro.readings["consistent"][controller],
                }
                for controller, reading in TDC_READINGS.items()
            },
            "favoured": repro.readings["favoured"],
            "rule": "a reading is consistent with the paper's figures when TDC holds every "
            "set-point of 1-2 mm and follows its model with the added mass (the statement "
            "checks of tdc-range and the TDC checks of added-mass); the evidence favours the "
            "only consistent reading",
        },
        "operating_range_mm": repro.ranges_mm(),
        "tdc_alternatives": {
            name: [c.to_dict() | {"tolerance": c.tolerance} for c in judged]
            for name, judged in repro.alternatives.items()
        },
        "sensitivity": [
            {
                "variant": r.variant.name,
                "description": r.variant.description,
                "model_error": r.variant.design_on_base,
                "operating_range_mm": {n: s.to_dict() for n, s in r.sweeps.items()},
                "verdicts": {k: c.verdict for k, c in r.claims.items()},
            }
            for r in repro.sensitivity
        ],
    }


def write_report(repro, folder: Path, info: RunInfo, drawn: FigureSet | None = None) -> dict:
    """Write the whole report into ``folder``; return claims.json's content.

    ``drawn``: the :class:`FigureSet` of ``folder / "figures"`` that already drew the
    figures of the experiments done first (``maglev reproduce`` draws them while the rest
    runs); default a new one. Each file is written whole (:mod:`maglevkit.atomic`); the
    caller makes the folder's set of files appear at once (``maglev reproduce`` stages it).
    """
    folder = Path(folder)
    drawn = FigureSet(folder / "figures", folder, repro.rig, repro.plan) if drawn is None else drawn
    figures = drawn.finish(repro)
    forces = drawn.forces(repro.section2)
    doc = build_document(repro, figures, forces, info)
    data = claims_json(repro, info)
    write_text(folder / "claims.json", json.dumps(data, indent=2, ensure_ascii=False) + "\n")
    write_html(folder / "report.html", doc)
    write_markdown(folder / "report.md", doc)
    return data
