"""PNG plots of the section 2 figures, each with a CSV of its data beside it.

Every writer takes the data object from :mod:`maglevkit.experiments.section2`, writes
``<stem>.png`` and ``<stem>.csv`` into ``out_dir`` atomically, and returns both paths.
Axes are in millimetres and newtons, and so are the CSV columns (:mod:`maglevkit.csvfile`:
``x_mm,z_mm,Fx_N,...``). Figures are drawn with Matplotlib's object interface (Agg
canvas, no pyplot state).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from maglevkit.atomic import atomic_path
from maglevkit.csvfile import write_csv
from maglevkit.experiments.section2 import ForceComparison, ForceMap, LineForces
from maglevkit.report.figures import draw_png
from maglevkit.units import MM


def _figure(size: tuple[float, float]):
    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.add_subplot()


def _save(fig: Figure, path: Path) -> Path:
    draw_png(_savefig, fig, path)  # in a worker inside figures.rendering_in_parallel
    return path


def _savefig(fig: Figure, path: Path) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)


def write_line_figure(
    data: LineForces, out_dir: str | os.PathLike, stem: str, title: str
) -> tuple[Path, Path]:
    """Force components against the varying coordinate (Figs. 2a, 2b)."""
    out = Path(out_dir)
    fig, ax = _figure((6.4, 4.2))
    for k, name in enumerate("xyz"):
        if np.any(np.abs(data.force[:, k]) > 1e-9 * np.abs(data.force).max()):
            ax.plot(data.position / MM, data.force[:, k], label=f"$F_{name}$")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(f"magnet centre {data.coordinate} (mm)")
    ax.set_ylabel("force (N)")
    ax.set_title(f"{title} ({data.current:g} A)")
    ax.legend()
    ax.grid(alpha=0.3)
    png = _save(fig, out / f"{stem}.png")
    c = data.centres
    f = data.force
    csv = write_csv(
        out / f"{stem}.csv",
        {"x": (c[:, 0], "mm"), "y": (c[:, 1], "mm"), "z": (c[:, 2], "mm"),
         "Fx": (f[:, 0], "N"), "Fy": (f[:, 1], "N"), "Fz": (f[:, 2], "N")},
    )
    return png, csv


def write_map_figure(
    data: ForceMap, out_dir: str | os.PathLike, stem: str, title: str
) -> tuple[Path, Path]:
    """Quiver plot of the force direction over the xz plane, coloured by log10 |F| (Figs. 3, 4).

    The winding's cross-section is drawn in grey; positions where the magnet would
    overlap it, or where the force vanishes by symmetry (below 1e-9 of the largest),
    carry no arrow.
    """
    out = Path(out_dir)
    gx, gz = np.meshgrid(data.x / MM, data.z / MM)
    fx, fz = data.force[..., 0], data.force[..., 2]
    mag = np.hypot(fx, fz)
    shown = data.valid & (mag > 1e-9 * mag.max())
    safe = np.where(shown, mag, 1.0)
    fig, ax = _figure((6.0, 6.4))
    core, outer, height = (v / MM for v in data.winding)
    for x0 in (-outer, core):
        ax.add_patch(Rectangle((x0, -height / 2), outer - core, height, color="0.8", zorder=0))
    q = ax.quiver(
        gx[shown],
        gz[shown],
        (fx / safe)[shown],
        (fz / safe)[shown],
        np.log10(mag[shown]),
        cmap="viridis",
        pivot="mid",
        angles="xy",
        scale=1.6 / np.diff(data.x[:2] / MM)[0],
        scale_units="xy",
        width=0.004,
    )
    fig.colorbar(q, ax=ax, label=r"$\log_{10}$ |F| (N)")
    axis = "".join(n for n, a in zip("xyz", data.axis, strict=True) if abs(a) > 0.5) or "tilted"
    ax.set_title(f"{title}: {axis}-directed moment ({data.current:g} A)")
    ax.set_xlabel("magnet centre x (mm)")
    ax.set_ylabel("magnet centre z (mm)")
    ax.set_aspect("equal")
    png = _save(fig, out / f"{stem}.png")
    gx_m, gz_m = np.meshgrid(data.x, data.z)
    csv = write_csv(
        out / f"{stem}.csv",
        {"x": (gx_m.ravel(), "mm"), "z": (gz_m.ravel(), "mm"), "Fx": (fx.ravel(), "N"),
         "Fy": (data.force[..., 1].ravel(), "N"), "Fz": (fz.ravel(), "N"),
         "valid": (data.valid.ravel(), "1")},
    )
    return png, csv


def write_comparison_figure(
    data: ForceComparison, out_dir: str | os.PathLike, stem: str, title: str
) -> tuple[Path, Path]:
    """Theoretical (eq. 2) and experimental (eq. 3) force against the gap (Fig. 5)."""
    out = Path(out_dir)
    fig, ax = _figure((6.4, 4.2))
    ax.plot(data.gap / MM, data.theory, label=f"theory, eq. (2), m = {data.moment:g} A m$^2$")
    ax.plot(data.gap / MM, data.experiment, "--", label="experiment, eq. (3)")
    ax.set_xlabel("gap h - z (mm)")
    ax.set_ylabel("levitation force (N)")
    ax.set_title(f"{title} ({data.current:g} A)")
    ax.legend()
    ax.grid(alpha=0.3)
    png = _save(fig, out / f"{stem}.png")
    csv = write_csv(
        out / f"{stem}.csv",
        {"gap": (data.gap, "mm"), "theory": (data.theory, "N"),
         "experiment": (data.experiment, "N")},
    )
    return png, csv


#: Section 2's figures: file stem -> (title, writer). The stems are the keys of
#: :func:`maglevkit.experiments.paper.section2_data`.
SECTION2_FIGURES = {
    "fig2a_levitation": ("Fig. 2a: levitation force at x = y = 0", write_line_figure),
    "fig2b_stabilizing": (
        "Fig. 2b: stabilizing force at y = 0, top face z = -14.5 mm",
        write_line_figure,
    ),
    "fig3_map_z_moment": ("Fig. 3", write_map_figure),
    "fig4_map_x_moment": ("Fig. 4", write_map_figure),
    "fig5_theory_vs_eq3": ("Fig. 5: theoretical and experimental force", write_comparison_figure),
}


def write_section2(data: dict, out_dir: str | os.PathLike) -> list[tuple[str, Path, Path]]:
    """Write every section 2 figure of ``data`` (stem -> data object) into ``out_dir``.

    Returns ``(title, png, csv)`` for each figure, in :data:`SECTION2_FIGURES` order.
    """
    written = []
    for stem, (title, writer) in SECTION2_FIGURES.items():
        png, csv = writer(data[stem], out_dir, stem, title)
        written.append((title, png, csv))
    return written
