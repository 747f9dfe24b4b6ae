"""Tables any report shows: run metrics, the rig's parameters, the designed gains and margins.

Each function turns numbers into a :class:`~maglevkit.report.html.Table` of text cells, with
the unit in the column title. No physics here.
"""

from __future__ import annotations

import math

import numpy as np

from maglevkit.control.specs import MARGIN_FLOOR
from maglevkit.experiments.claims import outcome_words
from maglevkit.plant.params import active_leaves
from maglevkit.report.html import Table

#: Code names in the parameters' documentation, and what they mean to a reader.
PLAIN_NAMES = {
    "SquareSolenoid.paper()": "computed for the paper's solenoid",
    "Rig.paper()": "the paper's rig",
}


def plain(text: str) -> str:
    """``text`` with the code names of :data:`PLAIN_NAMES` in words."""
    for code, words in PLAIN_NAMES.items():
        text = text.replace(code, words)
    return text


def num(x: float, fmt: str = ".3g") -> str:
    """``x`` formatted, or ``"n/a"`` when it is not finite."""
    return "n/a" if not np.isfinite(x) else format(x, fmt)


METRIC_HEADER = (
    "figure",
    "controller",
    "run",
    "outcome",
    "settling (s)",
    "python-control (s)",
    "overshoot (%)",
    "e_ss (mm)",
    "IAE (mm s)",
    "peak i (A)",
)


def metrics_rows(figure: str, controller: str, labels, traj, step_info=None) -> list[tuple]:
    """Rows of :func:`metrics_table`, one for each run of ``traj`` (labelled by ``labels``).

    ``step_info`` (n,), s: ``control.step_info``'s settling time of each run, a cross-check.
    """
    m = traj.metrics
    rows = []
    for k, label in enumerate(labels):
        rows.append(
            (
                figure,
                controller,
                label,
                outcome_words(str(traj.outcome[k])),
                num(m.settling_time[k]),
                "n/a" if step_info is None else num(step_info[k]),
                num(m.overshoot[k], ".1f"),
                num(m.steady_state_error[k] * 1e3),
                num(m.iae[k] * 1e3),
                num(m.peak_current[k]),
            )
        )
    return rows


def metrics_table(rows: list[tuple], caption: str = "") -> Table:
    """Step-response metrics (2 % settling from the step, overshoot, e_ss = r - z, IAE, peak i)."""
    return Table(METRIC_HEADER, tuple(rows), caption)


def rig_table(rig, caption: str = "") -> Table:
    """Every rig parameter: dotted path, value, unit, meaning."""
    rows = []
    for path, f, v in active_leaves(rig):
        rows.append(
            (
                path,
                f"{v:g}" if isinstance(v, float) else str(v),
                f.metadata["unit"] or "1",
                plain(f.metadata["doc"]),
            )
        )
    return Table(("parameter", "value", "unit", "meaning"), tuple(rows), caption)


def decibels(factor: float) -> str:
    """A gain factor in dB (``"+6.0 dB"``), ``"none"`` for 0 or infinity."""
    if factor <= 0 or not math.isfinite(factor):
        return "none"
    return f"{20 * math.log10(factor):+.2f} dB"


def gains_table(design, labels: dict[str, str]) -> Table:
    """Each controller's designed gains and its linear loop's margins, in dB and degrees.

    ``design`` is a :class:`~maglevkit.control.design.Design`; ``labels`` names the loops.
    A loop whose margins are below :data:`~maglevkit.control.design.MARGIN_FLOOR` says so.
    """
    rows = []
    for name, loop in design.loops.items():
        gains = "; ".join(f"{k} = {float(v):.4g} {u}".rstrip() for k, (v, u) in loop.gains.items())
        m = loop.margins
        rows.append(
            (
                labels.get(name, name),
                gains,
                f"{decibels(m.gain_upper)} up, {decibels(m.gain_lower)} down",
                f"{m.phase:.3g} deg at {m.crossover:.3g} rad/s",
                "; ".join(loop.warnings()) or "none",
            )
        )
    return Table(
        ("controller", "gains", "gain margins", "phase margin", "below the floor"),
        tuple(rows),
        f"Controller gains, designed at z0 = {design.z0 * 1e3:g} mm on the sampled-data linear "
        "loop; margins at the plant input (the floor: "
        + design_floor_text()
        + ")",
    )


def design_floor_text() -> str:
    """The margin floor in words."""
    return (
        f"gain margin {MARGIN_FLOOR.gain_db:g} dB each way, phase margin "
        f"{MARGIN_FLOOR.phase_deg:g} deg"
    )
