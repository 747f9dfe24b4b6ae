"""``maglev forces``: the section 2 figures (Figs. 2a, 2b, 3, 4, 5) as PNG with CSV beside.

Computes, for the paper's coil and magnet at ``--current`` (default 0.5 A, the paper's),
the levitation and stabilizing forces, the two force maps and the theory-vs-eq. (3)
comparison; writes ``<fig>.png`` and ``<fig>.csv`` into ``--out`` (all at once:
:func:`maglevkit.atomic.staged_dir`) and prints their paths.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from maglevkit.atomic import staged_dir
from maglevkit.commands.options import output_path
from maglevkit.errors import MaglevError
from maglevkit.progress import Progress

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
    # lazy: CLI start-up time (NumPy)
    from maglevkit.validate import in_range

    try:
        value = float(text)
    except ValueError:
        raise MaglevError(f"--current must be a number of amperes; got {text!r}") from None
    return in_range("--current", value, -MAX_CURRENT, MAX_CURRENT, "A")


def run(args: argparse.Namespace) -> int:
    """Validate the options, compute the five figures, write them, print where they are."""
    # lazy: CLI start-up time
    from maglevkit.experiments.paper import section2_data
    from maglevkit.plant import Rig
    from maglevkit.report.figures import rendering_in_parallel
    from maglevkit.report.section2_plots import write_section2

    current = _current(args.current)
    out = output_path("--out", args.out, "dir")
    progress = Progress(2)
    data = section2_data(Rig.paper(), current)
    progress.step("computed Figs. 2a, 2b, 3, 4, 5")
    with staged_dir(out) as stage, rendering_in_parallel():  # the figures appear at once
        written = write_section2(data, stage)
    progress.step("wrote the figures")
    for _title, png, csv in written:
        print(f"wrote {out / Path(png).name} ({Path(csv).name} beside it)")
    return 0
