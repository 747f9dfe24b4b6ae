"""``maglev forces``: the section 2 figures (Figs. 2a, 2b, 3, 4, 5) as PNG with CSV beside.

Computes, for the paper's coil and magnet at ``--current`` (default 0.5 A, the paper's),
the levitation and stabilizing forces, the two force maps and the theory-vs-eq. (3)
comparison; writes ``<fig>.png`` and ``<fig>.csv`` into ``--out`` and prints their paths.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from maglevkit.errors import MaglevError
from maglevkit.progress import Progress
from maglevkit.validate import in_range

#: Largest coil current accepted, A (far beyond what the AWG 24 winding carries).
MAX_CURRENT = 10.0


def add_parser(subparsers) -> None:
    """Register ``maglev forces``."""
    p = subparsers.add_parser(
        "forces",
        help="section 2: force curves and maps of the coil and magnet (PNG + CSV)",
        description="Compute the paper's section 2 figures (Figs. 2a, 2b, 3, 4, 5) for its "
        "coil and magnet and write each as PNG with a CSV of its data beside it.",
    )
    p.add_argument(
        "--out",
        default="maglev-results/forces",
        metavar="DIR",
        help="output directory (default maglev-results/forces)",
    )
    p.add_argument(
        "--current", default="0.5", metavar="A", help="coil current, A (default 0.5, the paper's)"
    )
    p.set_defaults(func=run)


def _current(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise MaglevError(f"--current must be a number of amperes; got {text!r}") from None
    return in_range("--current", value, -MAX_CURRENT, MAX_CURRENT, "A")


def run(args: argparse.Namespace) -> int:
    """Validate the options, compute the five figures, write them, print where they are."""
    from maglevkit.experiments import section2
    from maglevkit.report import section2_plots as plots

    current = _current(args.current)
    out = Path(args.out)
    jobs = [
        (
            "fig2a_levitation",
            "Fig. 2a: levitation force at x = y = 0",
            section2.fig2a_levitation,
            plots.write_line_figure,
        ),
        (
            "fig2b_stabilizing",
            "Fig. 2b: stabilizing force at y = 0, top face z = -14.5 mm",
            section2.fig2b_stabilizing,
            plots.write_line_figure,
        ),
        ("fig3_map_z_moment", "Fig. 3", section2.fig3_map, plots.write_map_figure),
        ("fig4_map_x_moment", "Fig. 4", section2.fig4_map, plots.write_map_figure),
        (
            "fig5_theory_vs_eq3",
            "Fig. 5: theoretical and experimental force",
            section2.fig5_comparison,
            plots.write_comparison_figure,
        ),
    ]
    progress = Progress(len(jobs))
    for stem, title, compute, write in jobs:
        png, csv = write(compute(current), out, stem, title)
        progress.step(stem)
        print(f"wrote {png} ({csv.name} beside it)")
    return 0
