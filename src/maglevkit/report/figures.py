"""Figures for the reproduction report and ``maglev simulate``: PNG with a CSV beside each.

No physics here: a figure is a list of panels, each a list of named series of (x, y)
numbers in the units of its axis labels. :func:`write_figure` draws the panels with
Matplotlib's object interface (no pyplot, no display, no global state) and writes the
same numbers as a wide CSV beside the PNG (:func:`write_panels_csv`). Both files are
written atomically. Inside :func:`rendering_in_parallel`, the PNGs are drawn by worker
processes, one per core, while the caller goes on; the block ends when all are written.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
import pickle
import re
import signal
import unicodedata
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from multiprocessing.pool import AsyncResult, Pool
from pathlib import Path

import numpy as np
from matplotlib.colors import to_hex, to_rgb
from matplotlib.figure import Figure

from maglevkit.atomic import atomic_path
from maglevkit.csvfile import write_csv
from maglevkit.units import MM, SCALE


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
        A Matplotlib colour (e.g. ``"C1"``, ``"#1f77b4"``); default: the next in the cycle.
    legend : bool
        Whether the legend lists it (the CSV always does).
    width : float, optional
        Line width (or marker size for a marker style), points; default Matplotlib's.
        Series drawn later on top of wider ones stay visible where they coincide.
    hollow : bool
        Draw markers unfilled, so a marker under another still shows.
    column : str, optional
        The series' channel name in the figure's CSV (e.g. ``"z 1.5 mm"``); default its
        label, prefixed by its panel's title when the figure has several panels.
    """

    label: str
    x: Sequence[float] | np.ndarray
    y: Sequence[float] | np.ndarray
    style: str = "-"
    color: str | None = None
    legend: bool = True
    width: float | None = None
    hollow: bool = False
    column: str | None = None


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
        Whether the figure's legend (one, above the panels, each text once) lists this
        panel's entries.
    key : tuple of (str, str)
        Line styles explained in the legend itself: ``(format string, meaning)`` pairs,
        drawn in black after the series' entries (e.g. ``("--", "reference")``).
    xspans, yspans : tuple of (float, float, str)
        Shaded bands across x (or y) from the first to the second value, with a legend text
        (e.g. a calibration span, a tolerance band).
    xmarks : tuple of (float, str)
        Vertical lines at x, with a legend text (e.g. the ends of a sweep).
    ylim : (float, float), optional
        The y limits; default Matplotlib's. The title should then say what is off the axis.
    csv : bool
        Whether the figure's CSV holds this panel's numbers (False for a zoom on numbers
        another panel already holds).
    xlog : bool
        A logarithmic x axis (a frequency axis).
    square : bool
        Equal scales on x and y (a complex plane).
    """

    title: str
    xlabel: str
    ylabel: str
    series: tuple[Series, ...]
    yticklabels: tuple[str, ...] | None = None
    legend: bool = True
    key: tuple[tuple[str, str], ...] = ()
    xspans: tuple[tuple[float, float, str], ...] = ()
    yspans: tuple[tuple[float, float, str], ...] = ()
    xmarks: tuple[tuple[float, str], ...] = ()
    ylim: tuple[float, float] | None = None
    csv: bool = True
    xlog: bool = False
    square: bool = False


def write_figure(
    path: str | os.PathLike,
    panels: Sequence[Panel],
    title: str = "",
    dpi: int = 110,
    data: Mapping[str, tuple] | None = None,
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
    data : mapping of str to (array_like, str), optional
        The CSV's columns instead of the panels' numbers: ``name -> (SI values, unit)``, as
        :func:`maglevkit.csvfile.write_csv` takes them (for a figure whose plotted numbers,
        such as category rows, are not the data a reader wants).

    Returns
    -------
    (png, csv) : tuple of Path
    """
    if not panels:
        raise ValueError("panels must hold at least one Panel; got none")
    png = Path(path)
    draw_png(_render, png, panels, title, dpi)
    csv = png.with_suffix(".csv")
    return png, write_panels_csv(csv, panels) if data is None else write_csv(csv, data)


#: The worker pool and the PNGs it is drawing, while :func:`rendering_in_parallel` is open.
_PARALLEL: list[tuple[Pool, list[AsyncResult]]] = []


def draw_png(draw: Callable[..., object], *args: object) -> None:
    """``draw(*args)``, which writes one PNG: in place, or inside
    :func:`rendering_in_parallel` by a worker process (``draw`` and ``args`` picklable)."""
    if not _PARALLEL:
        draw(*args)
        return
    pool, pending = _PARALLEL[-1]
    # Pickled now, in the caller's thread: the pool's own feeder thread would pickle them
    # later, while this thread goes on building figures (Matplotlib is not thread-safe)
    # and may change what the arguments refer to.
    pending.append(pool.apply_async(_draw_pickled, (pickle.dumps((draw, args)),)))


def _draw_pickled(blob: bytes) -> None:
    """:func:`draw_png`'s call in a worker: ``draw(*args)`` from their pickle."""
    draw, args = pickle.loads(blob)
    draw(*args)


@contextlib.contextmanager
def rendering_in_parallel(workers: int | None = None) -> Iterator[None]:
    """Within the block, :func:`draw_png` (so :func:`write_figure`) hands each PNG to one of
    ``workers`` processes (default: one per core) and returns at once; leaving the block
    waits for every PNG and raises the first drawing error.

    On any exception in the block or while waiting (SIGINT's ``KeyboardInterrupt``,
    SIGTERM's :class:`~maglevkit.signals.Terminated`, a drawing error), the workers are
    terminated at once, so a stopped command leaves no process behind and waits for
    nothing. The workers ignore SIGINT (Ctrl-C reaches the whole process group; the caller
    stops them) and die on SIGTERM. Where processes cannot be forked, PNGs are drawn in
    place.
    """
    if "fork" not in multiprocessing.get_all_start_methods():
        yield
        return
    context = multiprocessing.get_context("fork")  # the workers inherit Matplotlib loaded
    pool = context.Pool(workers or os.cpu_count() or 1, initializer=_worker_signals)
    pending: list[AsyncResult] = []
    _PARALLEL.append((pool, pending))
    try:
        yield
        for done in pending:
            done.get()
    except BaseException:
        pool.terminate()
        raise
    else:
        pool.close()
    finally:
        _PARALLEL.pop()
        pool.join()


def _worker_signals() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


#: The fixed layout of :func:`write_figure`, inches: the figure's title, a row of the
#: legend, a panel's title, an x axis (ticks and label) below a panel, the left margin (y
#: ticks and label; :data:`_LAYOUT_CHAR` per character of the widest tick name), the right.
_LAYOUT = {"title": 0.4, "legend_row": 0.19, "panel_title": 0.32, "x_axis": 0.52,
           "left": 0.8, "right": 0.15}
_LAYOUT_CHAR = 0.072


def _render(png: Path, panels: Sequence[Panel], title: str, dpi: int) -> None:
    """Draw ``panels`` one above the other into the PNG ``png`` (:func:`write_figure`).

    The layout is fixed (:data:`_LAYOUT`), worked out from the figure's parts, not
    measured: Matplotlib's constrained layout measured every text and took about half of
    each figure's drawing time.
    """
    n = len(panels)
    width, height = 8.0, 1.6 + 2.5 * n
    fig = Figure(figsize=(width, height))
    axes = fig.subplots(n, 1, squeeze=False)[:, 0]
    entries: dict = {}
    for ax, panel in zip(axes, panels, strict=True):
        _draw(ax, panel)
        if panel.legend:
            handles, labels = ax.get_legend_handles_labels()
            for h, text in zip(handles, labels, strict=True):
                entries.setdefault(text, h)  # one entry per text, for the whole figure
    top = 0.08  # inches from the top edge down to the first panel's title
    if title:
        fig.suptitle(title, y=1.0 - top / height, va="top")
        top += _LAYOUT["title"]
    if entries:
        longest = max(len(text) for text in entries)
        ncol = max(1, min(len(entries), 4, 150 // (longest + 4)))
        fig.legend(
            entries.values(),
            entries.keys(),
            loc="upper center",
            bbox_to_anchor=(0.5, 1.0 - top / height),
            ncol=ncol,
            fontsize="small",
            frameon=False,
        )
        top += 0.1 + _LAYOUT["legend_row"] * math.ceil(len(entries) / ncol)
    top += _LAYOUT["panel_title"]
    names = max((max(map(len, p.yticklabels)) for p in panels if p.yticklabels), default=0)
    left = max(_LAYOUT["left"], 0.45 + _LAYOUT_CHAR * names)
    bottom = _LAYOUT["x_axis"] + 0.05
    gap = _LAYOUT["x_axis"] + _LAYOUT["panel_title"]
    axes_height = (height - top - bottom - gap * (n - 1)) / n
    fig.subplots_adjust(left=left / width, right=1.0 - _LAYOUT["right"] / width,
                        top=1.0 - top / height, bottom=bottom / height,
                        hspace=gap / axes_height)
    with atomic_path(png) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")


def _draw(ax, panel: Panel) -> None:
    """Draw one panel on Matplotlib axes ``ax``."""
    for lo, hi, text in panel.xspans:
        ax.axvspan(lo, hi, color="0.85", alpha=0.6, lw=0, label=text, zorder=0)
    for lo, hi, text in panel.yspans:
        ax.axhspan(lo, hi, color="0.85", alpha=0.6, lw=0, label=text, zorder=0)
    for x, text in panel.xmarks:
        ax.axvline(x, color="0.4", ls=(0, (1, 2)), lw=1.0, label=text, zorder=1)
    for z, s in enumerate(panel.series):
        kwargs: dict = {} if s.color is None else {"color": s.color}
        marker = any(c in s.style for c in "o.xs^v+*dD")
        if s.width is not None:
            kwargs["markersize" if marker else "linewidth"] = s.width
        if s.hollow:
            kwargs["markerfacecolor"] = "none"
        label = s.label if s.legend else f"_{s.label}"
        x, y = np.asarray(s.x, float), np.asarray(s.y, float)
        ax.plot(x, y, s.style, label=label, zorder=2 + z / max(len(panel.series), 1), **kwargs)
    for style, text in panel.key:
        ax.plot([], [], style, color="k", label=text)
    ax.set_title(panel.title)
    ax.set_xlabel(panel.xlabel)
    ax.set_ylabel(panel.ylabel)
    ax.grid(True, alpha=0.3)
    if panel.yticklabels is not None:
        ax.set_yticks(range(len(panel.yticklabels)), panel.yticklabels)
        ax.set_ylim(-0.5, len(panel.yticklabels) - 0.5)
    if panel.ylim is not None:
        ax.set_ylim(*panel.ylim)
    if panel.xlog:
        ax.set_xscale("log")
    if panel.square:
        ax.set_aspect("equal", adjustable="datalim")



def write_panels_csv(path: str | os.PathLike, panels: Sequence[Panel]) -> Path:
    """The panels' numbers as a wide CSV (:mod:`maglevkit.csvfile`), in the axes' units.

    When every series shares one x axis (a time series, say), the first column is that
    axis (``t_s``) and each series is one column; otherwise each series is an x column
    (``NAME_x``) and a y column. A series' name is its label (or its ``column``), prefixed
    by its panel's title when the figure has several panels, made a plain channel name
    (``z_1.5mm``; :func:`_clean`); the unit is the one in its axis label's parentheses
    (``"position (mm)"``), or ``1``. Shorter series are padded with ``nan``.
    """
    series = [(p, s) for p in panels if p.csv for s in p.series]
    xs = [np.asarray(s.x, float).ravel() for _, s in series]
    ys = [np.asarray(s.y, float).ravel() for _, s in series]
    for (_, s), x, y in zip(series, xs, ys, strict=True):
        if x.shape != y.shape:
            raise ValueError(f"series {s.label!r} must have as many x as y; got {x.size}, {y.size}")
    shared = bool(xs) and all(x.shape == xs[0].shape and np.array_equal(x, xs[0]) for x in xs)
    length = max((x.size for x in xs), default=0)
    columns: dict[str, tuple[np.ndarray, str]] = {}
    if shared:
        columns[_axis_name(panels[0].xlabel)] = (xs[0], axis_unit(panels[0].xlabel))
    for (p, s), x, y in zip(series, xs, ys, strict=True):
        default = s.label if len(panels) == 1 else f"{p.title}: {s.label}"
        name = _unique(_clean(s.column or default), columns)
        if not shared:
            columns[f"{name}_x"] = (_pad(x, length), axis_unit(p.xlabel))
        columns[name] = (_pad(y, length), axis_unit(p.ylabel))
    return write_csv(path, columns, si=False)


def axis_unit(label: str) -> str:
    """The unit in an axis label's last parentheses, ``"position z (mm)"`` -> ``"mm"``; ``1``
    when there is none the package knows."""
    head, sep, tail = label.rpartition("(")
    unit = tail.rstrip().removesuffix(")") if sep and tail.rstrip().endswith(")") else ""
    return unit if unit in SCALE and unit else "1"


def _axis_name(label: str) -> str:
    """An axis label without its unit: ``"time (s)"`` -> ``"time"``."""
    head, sep, _ = label.rpartition("(")
    name = _clean(head if sep else label) or "x"
    return "t" if name == "time" else name


#: Units a label's number is joined to in a channel name (``"1.5 mm"`` -> ``"1.5mm"``).
_LABEL_UNITS = re.compile(r"(\d)\s+(mm|mN|g|A|s|V|T)\b")


def _clean(text: str) -> str:
    """``text`` as a CSV channel name: ASCII letters, digits and ``.+-@%``, words joined by
    ``_``, a number joined to its unit: ``"z 1.5 mm"`` -> ``"z_1.5mm"``,
    ``"x_m - z TDC (x̂_b difference)"`` -> ``"x_m-z_TDC_x_b_difference"``,
    ``"TDC (literal eq. 20)"`` -> ``"TDC_literal_eq_20"``."""
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    text = _LABEL_UNITS.sub(r"\1\2", text.replace("'", ""))
    text = re.sub(r"\s+-\s+", "-", text)
    text = re.sub(r"(?<!\d)\.|\.(?!\d)", "", text)  # a full stop, not a decimal point
    return re.sub(r"[^A-Za-z0-9.+@%-]+", "_", text).strip("_")


def _unique(name: str, taken: dict) -> str:
    out, k = name, 2
    while out in taken:
        out, k = f"{name}_{k}", k + 1
    return out


def _pad(values: np.ndarray, length: int) -> np.ndarray:
    return np.concatenate([values, np.full(length - values.size, np.nan)])


# --------------------------------------------------------------------------------------
# Panels of the experiments' results (trajectories are maglevkit.sim.Trajectory objects)
# --------------------------------------------------------------------------------------

#: The key of the trajectory panels' line styles.
POSITION_KEY = (
    ("-", "solid: true position z"),
    (":", "dotted: Hall reading y (what the controller regulates)"),
    ("--", "dashed: set-point, or reference model x_m"),
)


def _width(k: int, n: int) -> float:
    """Line width of run k of n: wider first, so the later (drawn on top) stay visible."""
    return 2.6 - 1.6 * k / max(n - 1, 1)


def position_panel(
    title: str, runs: Sequence[tuple[str, object]], measured: bool = True, keep=None
) -> Panel:
    """True position of each run (solid), the Hall reading its controller regulates (dotted)
    and what it follows (dashed), in the run's colour; the legend names the runs and
    explains the styles.

    Parameters
    ----------
    title : str
    runs : sequence of (label, Trajectory)
        Run 0 of each trajectory is drawn.
    measured : bool
        Draw the measured position.
    keep : index array, optional
        The samples to draw (:func:`plot_samples`); default all.
    """
    keep = slice(None) if keep is None else keep
    series = []
    refs = [_reference(traj, keep) for _, traj in runs]
    shared = len(runs) > 1 and all(np.allclose(r[1], refs[0][1]) for r in refs)
    for k, ((label, traj), (what, r)) in enumerate(zip(runs, refs, strict=True)):
        t, color, w = traj.time[keep], f"C{k % 10}", _width(k, len(runs))
        series.append(Series(label, t, traj.z[0, keep] / MM, color=color, width=w,
                             column=f"z {label}"))
        if measured:
            y = traj.y[0, keep] / MM
            dark = _darker(color)  # so the reading shows on top of its own true position
            series.append(Series(f"{label}: Hall reading", t, y, ":", dark, False, 1.3,
                                 column=f"y {label}"))
        if not shared:
            name = "x_m" if what.endswith("x_m") else "r"
            series.append(Series(f"{label}: {what}", t, r, "--", color, False, 1.0,
                                 column=f"{name} {label}"))
    if shared:
        what, r = refs[0]
        name = "x_m" if what.endswith("x_m") else "r"
        series.append(Series(f"{what}, the same for every run", runs[0][1].time[keep], r, "--",
                             "k", False, 1.2, column=name))
    key = POSITION_KEY if measured else (POSITION_KEY[0], POSITION_KEY[2])
    if shared:
        key = (*key[:-1], ("--", f"dashed black: the {refs[0][0]}, the same for every run"))
    return Panel(title, "time (s)", "position (mm)", tuple(series), key=key)


def _darker(color: str) -> str:
    """``color`` at 55 % of its brightness, as ``#rrggbb``."""
    return to_hex(tuple(0.55 * c for c in to_rgb(color)))


def _reference(traj, keep) -> tuple[str, np.ndarray]:
    """What a run follows, in words, and its values in mm: the reference model where the
    controller has one, else the set-point."""
    if "xm" in traj.channels:
        return "reference model x_m", traj.xm[0, keep] / MM
    return "set-point", traj.r[0, keep] / MM


def robust_limits(values: Sequence[np.ndarray], spread: float = 0.5) -> tuple[float, float]:
    """y limits that show the bulk of ``values`` (the 0.5th to 99.5th percentiles of all of
    them, widened by ``spread`` of their span) rather than a few samples' peaks."""
    allv = np.concatenate([np.ravel(v) for v in values])
    allv = allv[np.isfinite(allv)]
    if allv.size == 0:
        return (0.0, 1.0)
    lo, hi = np.percentile(allv, [0.5, 99.5])
    pad = spread * max(hi - lo, 1e-9)
    return float(lo - pad), float(hi + pad)


def _clipped_title(title: str, labels, values, limits, unit: str) -> tuple[str, object]:
    """The title, naming the series that leave ``limits``, and the limits (None if none do)."""
    lo, hi = limits
    off = [
        (label, max(abs(np.nanmax(v)), abs(np.nanmin(v))))
        for label, v in zip(labels, values, strict=True)
        if np.nanmax(v) > hi or np.nanmin(v) < lo
    ]
    if not off:
        return title, None
    words = ", ".join(f"{label} to {peak:.2g} {unit}" for label, peak in off)
    if len(title) + len(words) > 70:
        return f"{title} (peaks of {len(off)} series off the axis)", limits
    return f"{title} (off the axis: {words})", limits


def current_panels(runs: Sequence[tuple[str, object]], keep=None) -> list[Panel]:
    """Coil current of run 0 of each trajectory, in the colours of :func:`position_panel`.

    The full scale, and, when some currents rise far above the holding currents (a
    disturbance driving TDC into the coil), a second panel zoomed on the holding currents
    (up to three times the largest run's median), so they are not squashed.
    """
    keep = slice(None) if keep is None else keep
    values = [traj.i[0, keep] for _, traj in runs]
    series = tuple(
        Series(label, traj.time[keep], v, color=f"C{k % 10}", width=_width(k, len(runs)),
               column=f"i {label}")
        for k, ((label, traj), v) in enumerate(zip(runs, values, strict=True))
    )
    full = Panel("coil current", "time (s)", "current (A)", series)
    top = 3.0 * max(float(np.median(np.abs(v))) for v in values)
    peak = max(float(np.nanmax(np.abs(v))) for v in values)
    if not top > 0 or peak <= 2.0 * top:
        return [full]
    zoom = Panel(
        "coil current, zoomed on the holding currents",
        "time (s)",
        "current (A)",
        series,
        ylim=(min(0.0, float(min(np.nanmin(v) for v in values))), top),
        csv=False,
    )
    return [full, zoom]


def tracking_panel(runs: Sequence[tuple[str, object]], keep=None) -> Panel | None:
    """The model-following error x_m - z of each run that has a reference model, mm; None
    when no run has one. Colours as in :func:`position_panel`."""
    keep = slice(None) if keep is None else keep
    chosen = [(k, label, traj) for k, (label, traj) in enumerate(runs) if "xm" in traj.channels]
    if not chosen:
        return None
    values = [(traj.xm[0, keep] - traj.z[0, keep]) / MM for _, _, traj in chosen]
    labels = [label for _, label, _ in chosen]
    title, ylim = _clipped_title(
        "tracking error of the model-following laws, x_m - z", labels, values,
        robust_limits(values), "mm",
    )
    return Panel(
        title,
        "time (s)",
        "x_m - z (mm)",
        tuple(
            Series(label, traj.time[keep], v, color=f"C{k % 10}", width=_width(k, len(runs)),
                   column=f"x_m - z {label}")
            for (k, label, traj), v in zip(chosen, values, strict=True)
        ),
        ylim=ylim,
    )


def trajectory_panels(title: str, runs, measured: bool = True, keep=None) -> list[Panel]:
    """Position (with the Hall reading), the tracking error where there is a reference model,
    and the coil current (:func:`current_panels`): the panels of one trajectory figure."""
    panels = [position_panel(title, runs, measured, keep)]
    tracking = tracking_panel(runs, keep)
    if tracking is not None:
        panels.append(tracking)
    return panels + current_panels(runs, keep)


def plot_samples(time: np.ndarray, max_points: int = 2000, events=(), window: float = 0.05):
    """Indices of the samples a figure draws: every k-th so that at most about
    ``max_points`` remain, plus every sample within ``window`` s after each event time
    (a one-sample spike and the fast response to it survive).

    Parameters
    ----------
    time : ndarray (T,)
        Sample times, s.
    max_points : int
    events : sequence of float
        Event times, s.
    window : float
        s.

    Returns
    -------
    ndarray of int
        Increasing sample indices.
    """
    n = time.size
    step = max(1, -(-n // max_points))
    keep = np.zeros(n, bool)
    keep[::step] = True
    keep[-1] = True
    for t0 in events:
        keep |= (time >= t0 - 2 * (time[1] - time[0])) & (time <= t0 + window)
    return np.flatnonzero(keep)


def split_runs(traj, labels: Sequence[str]) -> list[tuple[str, object]]:
    """A batch trajectory as ``(label, one-run trajectory)`` pairs."""
    return [(label, traj[k]) for k, label in enumerate(labels)]


def range_panel(
    title: str, rows: Sequence[tuple[str, object, object]], sweep_ends: bool = True
) -> Panel:
    """Which set-points each row holds: filled circles held, crosses not held; the sweep's
    ends marked (a range that reaches them may go on beyond).

    Parameters
    ----------
    title : str
    rows : sequence of (name, setpoints (n,) m, held (n,) bool)
    sweep_ends : bool
        Mark the first and last set-points of the sweep.
    """
    series = []
    ends: tuple = ()
    for y, (name, setpoints, held) in enumerate(rows):
        sp = np.asarray(setpoints, float) / MM
        ok = np.asarray(held, bool)
        yy = np.full(sp.shape, float(y))
        series.append(Series(f"{name}: held", sp[ok], yy[ok], "o", "tab:green", False))
        series.append(Series(f"{name}: not held", sp[~ok], yy[~ok], "x", "tab:red", False))
        if sweep_ends and sp.size:
            ends = ((sp[0], "ends of the sweep"), (sp[-1], "ends of the sweep"))
    key = (("o", "held"), ("x", "not held"))
    return Panel(
        title,
        "set-point (mm)",
        "",
        tuple(series),
        tuple(r[0] for r in rows),
        key=key,
        xmarks=ends,
    )


#: Marker shapes of the error panel's rows, one per controller.
_MARKERS = "osD^v<>ph*"


def error_panel(
    title: str, rows: Sequence[tuple[str, object, object]], band: float | None = None
) -> Panel:
    """Steady-state error (set-point minus final position) against the set-point.

    Each row has its own hollow marker, larger first, so coinciding rows all show.

    Parameters
    ----------
    title : str
    rows : sequence of (name, setpoints (n,) m, error (n,) m)
        NaN errors (runs that were not stable) are left out.
    band : float, optional
        The tracking band, m, shaded around zero.
    """
    series = []
    for k, (name, setpoints, error) in enumerate(rows):
        sp = np.asarray(setpoints, float) / MM
        e = np.asarray(error, float) / MM
        ok = np.isfinite(e)
        marker = _MARKERS[k % len(_MARKERS)]
        size = 11.0 - 6.0 * k / max(len(rows) - 1, 1)
        series.append(Series(name, sp[ok], e[ok], f"{marker}-", f"C{k % 10}", True, size, True))
    spans = () if band is None else ((-band / MM, band / MM, f"tracking band ±{band / MM:g} mm"),)
    return Panel(
        title, "set-point (mm)", "set-point - final position (mm)", tuple(series), yspans=spans
    )


def calibration_panels(curve) -> list[Panel]:
    """:func:`calibration_panel`, and the reading's error against the true position."""
    z = curve.z / MM
    error = Panel(
        "the reading's error",
        "true position z (mm)",
        "reading - true position (mm)",
        (
            Series("reading at 0 A", z, (curve.reading - curve.z) / MM, "-", "C0", width=2.2,
                   column="y-z at 0 A"),
            Series("reading at the holding current", z, (curve.reading_held - curve.z) / MM,
                   "-", "C1", column="y-z at the holding current"),
        ),
        xspans=((curve.span[0] / MM, curve.span[1] / MM, "calibration span"),),
    )
    return [calibration_panel(curve), error]


def calibration_panel(curve) -> Panel:
    """The sensor's calibration curve: the position the controller reads against the true
    position, at 0 A and at the current that holds the magnet there, the ideal line, and the
    calibration span shaded.

    Parameters
    ----------
    curve : maglevkit.experiments.paper.CalibrationCurve
    """
    z = curve.z / MM
    return Panel(
        "the sensor's calibration: reading against true position",
        "true position z (mm)",
        "reading y (mm)",
        (
            Series("reading at 0 A", z, curve.reading / MM, "-", "C0", width=2.2,
                   column="y at 0 A"),
            Series("reading at the holding current", z, curve.reading_held / MM, "-", "C1",
                   column="y at the holding current"),
            Series("ideal: reading = true position", z, z, "--", "0.3", width=1.0,
                   column="y ideal"),
        ),
        xspans=((curve.span[0] / MM, curve.span[1] / MM, "calibration span"),),
    )


def observer_panels(estimates: Sequence[tuple[str, object]], keep=None) -> list[Panel]:
    """The observer's estimates against the truth: velocity, then acceleration.

    Each TDC's run in its colour: the truth of that run solid, drawn on top, the estimate
    its law used dashed.

    Parameters
    ----------
    estimates : sequence of (label, ObserverEstimates)
        One per TDC, each from its own run.
    keep : index array, optional
        The samples to draw.
    """
    keep = slice(None) if keep is None else keep
    vel, acc = [], []
    # The estimates in reverse order: the first run's, often the smoother, is drawn on top.
    for k, (label, e) in reversed(list(enumerate(estimates))):
        t, c = e.time[keep], f"C{k % 10}"
        vel.append(Series(f"{label}: x̂_b", t, e.velocity_estimate[keep] / MM, "--", c, False, 1.2,
                          column=f"x_b {label}"))
        acc.append(Series(f"{label}: estimate", t, e.acceleration_estimate[keep], "--", c,
                          False, 1.4 - 0.7 * k / max(len(estimates) - 1, 1),
                          column=f"a estimate {label}"))
    for k, (label, e) in enumerate(estimates):
        t, c = e.time[keep], f"C{k % 10}"
        vel.append(Series(label, t, e.velocity[keep] / MM, "-", c, True, 2.2, column=f"v {label}"))
        acc.append(Series(f"{label}: truth", t, e.acceleration[keep], "-", c, False, 2.2,
                          column=f"a {label}"))
    key = (("-", "solid: the truth, in that run"), ("--", "dashed: what the law used"))
    values = [s.y for s in acc]
    title, ylim = _clipped_title(
        "acceleration", [s.label for s in acc], values, robust_limits(values), "m/s^2"
    )
    return [
        Panel("velocity, and the observer's estimate x̂_b", "time (s)", "velocity (mm/s)",
              tuple(vel), key=key),
        Panel(title, "time (s)", "acceleration (m/s^2)", tuple(acc), key=key, ylim=ylim),
    ]
