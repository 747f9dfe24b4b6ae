"""Figures for the reproduction report and ``maglev simulate``: PNG with a CSV beside each.

No physics here: a figure is a list of panels, each a list of named series of (x, y)
numbers in the units of its axis labels. :func:`write_figure` draws the panels with
Matplotlib's object interface (no pyplot, no display, no global state) and writes the
same numbers as CSV beside the PNG. Both files are written atomically.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from maglevkit.atomic import atomic_path


@dataclass(frozen=True)
class Series:
    """One curve or set of markers.

    Attributes
    ----------
    label : str
        The legend entry and the CSV's ``series`` column.
    x, y : array_like, shape (n,)
        The points, in the units of the panel's axis labels.
    style : str
        A Matplotlib format string, e.g. ``"-"``, ``"--"``, ``"o"``.
    color : str, optional
        A Matplotlib colour (e.g. ``"C1"``); default: the next in the cycle.
    legend : bool
        Whether the legend lists it (the CSV always does).
    """

    label: str
    x: Sequence[float] | np.ndarray
    y: Sequence[float] | np.ndarray
    style: str = "-"
    color: str | None = None
    legend: bool = True


@dataclass(frozen=True)
class Panel:
    """One set of axes.

    Attributes
    ----------
    title, xlabel, ylabel : str
        Axis texts; labels carry the unit, e.g. ``"position (mm)"``.
    series : tuple of Series
        What the panel shows.
    yticklabels : tuple of str, optional
        Category names for y = 0, 1, ...: for a chart of categories (e.g. one row per
        controller).
    legend : bool
        Whether to draw a legend.
    """

    title: str
    xlabel: str
    ylabel: str
    series: tuple[Series, ...]
    yticklabels: tuple[str, ...] | None = None
    legend: bool = True


def write_figure(
    path: str | os.PathLike, panels: Sequence[Panel], title: str = "", dpi: int = 110
) -> tuple[Path, Path]:
    """Draw ``panels`` one above the other into ``path`` (PNG) and their data into a CSV.

    Parameters
    ----------
    path : path-like
        The PNG file; the CSV goes beside it with the suffix ``.csv``.
    panels : sequence of Panel
        At least one.
    title : str
        The figure's title.
    dpi : int
        Resolution of the PNG.

    Returns
    -------
    (png, csv) : tuple of Path
    """
    if not panels:
        raise ValueError("panels must hold at least one Panel; got none")
    png = Path(path)
    fig = Figure(figsize=(7.0, 2.2 + 2.4 * len(panels)), layout="constrained")
    axes = fig.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, panel in zip(axes, panels, strict=True):
        for s in panel.series:
            colour = {} if s.color is None else {"color": s.color}
            label = s.label if s.legend else f"_{s.label}"
            ax.plot(np.asarray(s.x, float), np.asarray(s.y, float), s.style, label=label, **colour)
        ax.set_title(panel.title)
        ax.set_xlabel(panel.xlabel)
        ax.set_ylabel(panel.ylabel)
        ax.grid(True, alpha=0.3)
        if panel.yticklabels is not None:
            ax.set_yticks(range(len(panel.yticklabels)), panel.yticklabels)
            ax.set_ylim(-0.5, len(panel.yticklabels) - 0.5)
        if panel.legend and panel.series:
            ax.legend(fontsize="small", loc="best")
    if title:
        fig.suptitle(title)
    with atomic_path(png) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return png, write_panels_csv(png.with_suffix(".csv"), panels)


def write_panels_csv(path: str | os.PathLike, panels: Sequence[Panel]) -> Path:
    """The panels' numbers in long form: ``panel,series,x,y`` with a header naming the units.

    Each row is one point; ``panel`` is the panel's title, ``series`` the series label. The
    header's ``x`` and ``y`` entries carry the first panel's axis labels when every
    panel shares them.
    """
    xl = {p.xlabel for p in panels}
    yl = {p.ylabel for p in panels}
    header = [
        "panel",
        "series",
        xl.pop() if len(xl) == 1 else "x",
        yl.pop() if len(yl) == 1 else "y",
    ]
    target = Path(path)
    with atomic_path(target) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for p in panels:
            for s in p.series:
                x = np.asarray(s.x, float).ravel()
                y = np.asarray(s.y, float).ravel()
                pts = zip(x, y, strict=True)
                w.writerows((p.title, s.label, f"{a:.9g}", f"{b:.9g}") for a, b in pts)
    return target


# --------------------------------------------------------------------------------------
# Panels of the experiments' results (trajectories are maglevkit.sim.Trajectory objects)
# --------------------------------------------------------------------------------------

MM = 1e3  # m -> mm, for axis values


def position_panel(title: str, runs: Sequence[tuple[str, object]], measured: bool = False) -> Panel:
    """True position of each run (solid), what its controller follows (dashed), in its colour.

    The legend names the runs; the dashed (and dotted) curves share their run's colour.

    Parameters
    ----------
    title : str
    runs : sequence of (label, Trajectory)
        Run 0 of each trajectory is drawn.
    measured : bool
        Also draw the measured position (dotted), e.g. to show a spike.
    """
    series = []
    for k, (label, traj) in enumerate(runs):
        t, color = traj.time, f"C{k % 10}"
        series.append(Series(label, t, traj.z[0] * MM, color=color))
        if measured:
            series.append(Series(f"{label}: measured", t, traj.y[0] * MM, ":", color, False))
        ref = "xm" if "xm" in traj.channels else "r"
        what = "reference model" if ref == "xm" else "set-point"
        series.append(Series(f"{label}: {what}", t, getattr(traj, ref)[0] * MM, "--", color, False))
    return Panel(title, "time (s)", "position z (mm)", tuple(series))


def current_panel(runs: Sequence[tuple[str, object]]) -> Panel:
    """Coil current of run 0 of each trajectory, in the colours of :func:`position_panel`."""
    return Panel(
        "coil current",
        "time (s)",
        "current (A)",
        tuple(
            Series(label, traj.time, traj.i[0], color=f"C{k % 10}")
            for k, (label, traj) in enumerate(runs)
        ),
    )


def split_runs(traj, labels: Sequence[str]) -> list[tuple[str, object]]:
    """A batch trajectory as ``(label, one-run trajectory)`` pairs."""
    return [(label, traj[k]) for k, label in enumerate(labels)]


def range_panel(title: str, rows: Sequence[tuple[str, object, object]]) -> Panel:
    """Which set-points each row holds: filled circles held, crosses not held.

    Parameters
    ----------
    title : str
    rows : sequence of (name, setpoints (n,) m, held (n,) bool)
    """
    series = []
    for y, (name, setpoints, held) in enumerate(rows):
        sp = np.asarray(setpoints, float) * MM
        ok = np.asarray(held, bool)
        yy = np.full(sp.shape, float(y))
        series.append(Series(f"{name}: held", sp[ok], yy[ok], "go"))
        series.append(Series(f"{name}: not held", sp[~ok], yy[~ok], "rx"))
    return Panel(
        title, "set-point (mm)", "", tuple(series), tuple(r[0] for r in rows), legend=False
    )


def error_panel(title: str, rows: Sequence[tuple[str, object, object]]) -> Panel:
    """Steady-state error (set-point minus final position) against the set-point.

    Parameters
    ----------
    title : str
    rows : sequence of (name, setpoints (n,) m, error (n,) m)
        NaN errors (runs that were not held) are left out.
    """
    series = []
    for name, setpoints, error in rows:
        sp = np.asarray(setpoints, float) * MM
        e = np.asarray(error, float) * MM
        ok = np.isfinite(e)
        series.append(Series(name, sp[ok], e[ok], "o-"))
    return Panel(title, "set-point (mm)", "set-point - final position (mm)", tuple(series))
