"""``maglev compare``'s and ``maglev sweep``'s files: the leaderboard and the heatmaps.

No physics here: :mod:`maglevkit.experiments.compare` gives the numbers.

- :func:`leaderboard_table`: one row per controller, one column per test, each value in
  its column's unit; the best of each column ends in :data:`BEST` (every tie is marked).
- :func:`write_leaderboard`: ``leaderboard.md``, ``leaderboard.html`` and
  ``leaderboard.json`` in a folder.
- :func:`write_heatmap`: one map as a PNG with its values in a CSV beside it (one row per
  cell: x, y, value, in the axes' units; blank cells are NaN).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from maglevkit.atomic import atomic_path, write_text
from maglevkit.csvfile import write_csv
from maglevkit.experiments.compare import COLUMNS
from maglevkit.experiments.paper import LABELS
from maglevkit.report.html import Document, FigureRef, Section, Table, write_html
from maglevkit.report.markdown import render_markdown, table_markdown

#: What marks the best value of a column.
BEST = " ★"

#: The CSV units of the maps' axes (the header's unit must be a known one).
_CSV_UNITS = {"samples": "1", "x": "1"}


def _value(v: float | None) -> str:
    return "failed" if v is None else f"{v:g}"


def leaderboard_table(result) -> Table:
    """The leaderboard of a :class:`~maglevkit.experiments.compare.Result` as a Table."""
    best = result.best()
    names = result.battery.headers()
    header = ("controller", *(f"{names[c.key]} ({c.unit}, "
                              f"{'max' if c.higher_is_better else 'min'})" for c in COLUMNS))
    rows = []
    for name in result.controllers:
        cells = [LABELS.get(name, name)]
        for c in COLUMNS:
            text = _value(result.rows[name][c.key])
            cells.append(text + (BEST if name in best[c.key] else ""))
        rows.append(tuple(cells))
    return Table(header, tuple(rows), f"{BEST.strip()} the best of each column; failed: the "
                 "magnet was not caught or held")


def _document(result, figures: list[FigureRef]) -> Document:
    ranges = Table(
        ("controller", "range", "mass -30 %", "mass +30 %", "R +30 %", "eq. (2) plant"),
        tuple(
            (LABELS.get(n, n), *(result.ranges[n][k] for k in (
                "range_mm", "range_mass_minus_mm", "range_mass_plus_mm", "range_r_plus_mm",
                "range_eq2_mm")))
            for n in result.controllers
        ),
        "operating ranges (the hold rule; in brackets the stability rule alone), the "
        "controllers designed on the nominal rig",
    )
    return Document(
        "Controller comparison",
        (f"Every controller designed from its stated specifications on the nominal rig and run "
         f"through the same battery. Hold rule: {result.battery.hold.describe()}. "
         f"{result.run_samples:,} run-samples.",),
        (
            Section("Leaderboard", tables=(leaderboard_table(result), ranges)),
            Section("Robustness maps", figures=tuple(figures)),
        ),
    )


def write_leaderboard(out: Path, result, figures: list[FigureRef]) -> list[Path]:
    """``leaderboard.md``, ``.html`` and ``.json`` of ``result`` in ``out``; the paths."""
    doc = _document(result, figures)
    md = write_text(out / "leaderboard.md", render_markdown(doc))
    html = write_html(out / "leaderboard.html", doc)
    js = write_text(out / "leaderboard.json", to_json(result.to_dict()))
    return [md, html, js]


def to_json(data: dict) -> str:
    """``data`` as the JSON text every path prints (sorted keys, so runs compare as text)."""
    return json.dumps(data, indent=1, sort_keys=True) + "\n"


def leaderboard_text(result) -> str:
    """The leaderboard as the terminal prints it."""
    return table_markdown(leaderboard_table(result))


def write_heatmap(path: str | os.PathLike, m) -> tuple[Path, Path]:
    """``m`` (a :class:`~maglevkit.experiments.compare.Map`) as a PNG and its CSV beside."""
    path = Path(path)
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.subplots()
    values = np.ma.masked_invalid(m.values)
    image = ax.pcolormesh(_edges(m.x), _edges(m.y), values, cmap="viridis", shading="flat")
    fig.colorbar(image, ax=ax, label=f"{m.value_label} ({m.value_unit})")
    for i, y in enumerate(m.y):
        for j, x in enumerate(m.x):
            if np.isfinite(m.values[i, j]) and m.values.size <= 120:
                ax.text(x, y, f"{m.values[i, j]:.3g}", ha="center", va="center", fontsize=7,
                        color="white")
    ax.set_xlabel(f"{m.x_label} ({m.x_unit})")
    ax.set_ylabel(f"{m.y_label} ({m.y_unit})")
    ax.set_title(m.title, fontsize=10)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    yy, xx = np.meshgrid(m.y, m.x, indexing="ij")
    csv = write_csv(
        path.with_suffix(".csv"),
        {
            _name(m.x_label): (xx.ravel(), _CSV_UNITS.get(m.x_unit, m.x_unit)),
            _name(m.y_label): (yy.ravel(), _CSV_UNITS.get(m.y_unit, m.y_unit)),
            _name(m.value_label): (m.values.ravel(), _CSV_UNITS.get(m.value_unit, m.value_unit)),
        },
        meta={"map": m.title},
        si=False,
    )
    return path, csv


def _name(label: str) -> str:
    return label.replace(" ", "_").replace("|", "").replace(",", "")


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around ``centres`` (k,), increasing: midpoints, the ends mirrored."""
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


def write_maps(out: Path, result) -> list[FigureRef]:
    """Every map of ``result`` as ``maps/<controller>-<map>.png`` (+ CSV); their references."""
    refs = []
    (out / "maps").mkdir(parents=True, exist_ok=True)
    for name, maps in result.maps.items():
        for key, m in maps.items():
            png, csv = write_heatmap(out / "maps" / f"{name}-{key}.png", m)
            refs.append(FigureRef(f"maps/{png.name}", f"{LABELS.get(name, name)}: {m.title}",
                                  f"maps/{csv.name}"))
    return refs
