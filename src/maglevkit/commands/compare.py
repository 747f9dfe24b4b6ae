"""``maglev compare``: every controller through one battery; the leaderboard and the maps.

Parses the options, runs :func:`maglevkit.experiments.compare.compare` (in process, or on a
Dask cluster with ``--scheduler``), and writes ``leaderboard.md``, ``leaderboard.html``,
``leaderboard.json`` and ``maps/`` (PNG + CSV) into ``--out`` at once
(:func:`maglevkit.atomic.staged_dir`). The leaderboard goes to stdout; with ``--json`` the
JSON does, and the leaderboard goes to stderr.
"""

from __future__ import annotations

import argparse
import sys

from maglevkit.atomic import staged_dir
from maglevkit.commands.options import (
    add_plant_rig_option,
    add_rig_option,
    add_spec_option,
    output_path,
    plant_rig,
    rig_from_args,
    specs,
)
from maglevkit.errors import MaglevError

SCHEDULER_HELP = (
    "where the engine's batch calls run: local (a dask.distributed LocalCluster on this "
    "machine) or tcp://HOST:PORT (a running dask scheduler, which must answer within 10 s); "
    "default: in this process"
)


def add_parser(subparsers) -> None:
    """Register ``maglev compare``."""
    p = subparsers.add_parser(
        "compare",
        help="run every controller through one battery; write the leaderboard and maps",
        description="Design every controller on the rig from its stated specifications, run "
        "each through the same battery (operating range, steps, disturbances, loads, model "
        "errors, noise, delay, current), and write the leaderboard (Markdown, HTML, JSON) "
        "and robustness maps (PNG + CSV).",
    )
    p.add_argument("--controllers", metavar="A,B,...",
                   help="comma-separated controller names (default: all of them)")
    add_rig_option(p)
    add_plant_rig_option(p)
    add_spec_option(p)
    p.add_argument("--quick", action="store_true", help="a short battery (fewer, shorter runs)")
    p.add_argument("--out", default="maglev-results/compare", metavar="DIR",
                   help="output directory (default maglev-results/compare)")
    p.add_argument("--json", action="store_true", help="print leaderboard.json to stdout")
    p.add_argument("--scheduler", metavar="local|tcp://HOST:PORT", help=SCHEDULER_HELP)
    p.set_defaults(func=run)


def controller_list(text: str | None) -> list[str] | None:
    """The names of ``--controllers`` (None: all); each must be known.

    Raises
    ------
    MaglevError
        For an empty list, a repeated name or an unknown one (the message lists the names).
    """
    # lazy: CLI start-up time
    from maglevkit.experiments.paper import CHOICES

    if text is None:
        return None
    names = [n.strip() for n in text.split(",")]
    for n in names:
        if n not in CHOICES:
            raise MaglevError(f"--controllers must name some of {', '.join(CHOICES)}; got {n!r}")
    if len(set(names)) != len(names):
        raise MaglevError(f"--controllers names a controller twice: {text!r}")
    return names


def run(args: argparse.Namespace) -> int:
    """Check the options, run the battery, write the files, print the leaderboard."""
    # lazy: CLI start-up time (Numba, dask, matplotlib)
    from maglevkit.experiments.compare import Battery, compare
    from maglevkit.experiments.runner import runner
    from maglevkit.report.compare import leaderboard_text, to_json, write_leaderboard, write_maps

    names = controller_list(args.controllers)
    rig = rig_from_args(args)
    plant = plant_rig(args, rig)
    design_specs = specs(args)
    out = output_path("--out", args.out, "dir")
    battery = (Battery.quick() if args.quick else Battery()).for_rig(rig)
    with runner(args.scheduler) as where:
        print(f"running the battery ({where.name})", file=sys.stderr)
        result = compare(names, rig, plant, battery, where, design_specs)
    with staged_dir(out) as stage:
        figures = write_maps(stage, result)
        write_leaderboard(stage, result, figures)
    table = leaderboard_text(result)
    if args.json:
        print(table, file=sys.stderr)
        sys.stdout.write(to_json(result.to_dict()))
    else:
        print(table)
    print(f"wrote {out}/leaderboard.md, .html, .json and {len(figures)} maps in {out}/maps",
          file=sys.stderr)
    return 0
