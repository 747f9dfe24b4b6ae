"""``maglev reproduce``: every experiment of the paper, the claims, and the report.

Parses the options, runs :func:`maglevkit.experiments.reproduction.reproduce` (section 4,
Fig. 5's comparison and the sensitivity study), and has
:func:`maglevkit.report.reproduction.write_report` write the report into DIR. The work
is spread over the cores: worker processes (one per core,
:func:`maglevkit.report.figures.rendering_in_parallel`) draw each part's figures as soon
as its runs are done, while the other experiments run. (The workers are forked before
the experiments start and only draw: Numba's parallel kernels, such as section 2's field
maps, run in this process alone, as they are not safe after a fork.) Every file is
written into a staging folder next to DIR, which then takes DIR's place in one exchange
(:func:`maglevkit.atomic.staged_dir`): DIR holds the old report or the new one, never a
mix, and a run that fails or is stopped part-way leaves the earlier results as they were
and no worker behind. Progress goes to stderr; the claims table to stdout at the end, or,
with ``--json``, claims.json to stdout and the table to stderr.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from dataclasses import replace
from typing import Any

from maglevkit.atomic import staged_dir
from maglevkit.commands.options import (
    add_controller_file_option,
    add_plant_rig_option,
    add_rig_option,
    add_spec_option,
    controller_file,
    output_path,
    plant_rig,
    rig_from_args,
    specs,
)
from maglevkit.errors import MaglevError


def add_parser(subparsers) -> None:
    """Register ``maglev reproduce``."""
    p = subparsers.add_parser(
        "reproduce",
        help="run the paper's experiments and write the claims report",
        description="Run every experiment of the paper on the simulated rig, judge each "
        "claim, and write report.html, report.md, claims.json and the figures (PNG + CSV). "
        "On another rig (--rig) the paper's set-points, sweep, spike, bands, load and "
        "impulse are mapped about its design_z0 to its stops (Plan.for_rig).",
    )
    p.add_argument(
        "--out",
        default="maglev-results",
        metavar="DIR",
        help="output directory (default maglev-results)",
    )
    p.add_argument("--quick", action="store_true", help="a short run (fewer, shorter runs)")
    p.add_argument("--json", action="store_true", help="print claims.json to stdout")
    add_rig_option(p)
    add_plant_rig_option(p)
    add_spec_option(p)
    add_controller_file_option(p, repeatable=True)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compute everything (the figures drawn meanwhile), write the pages, print the claims."""
    # lazy: CLI start-up time
    from maglevkit.experiments import paper, reproduction
    from maglevkit.progress import Progress
    from maglevkit.report.figures import rendering_in_parallel
    from maglevkit.report.reproduction import FigureSet, RunInfo, summary_text, write_report

    out = output_path("--out", args.out, "dir")
    rig, fixed = _rig_and_files(args)
    plant = plant_rig(args, rig)
    plan = replace(
        (paper.Plan.quick() if args.quick else paper.Plan()).for_rig(rig),
        specs=specs(args),
        design_rig=None if plant is None else rig,
        fixed=fixed,
    )
    progress = Progress(reproduction.steps_total(plan))
    runs_on = rig if plant is None else plant
    with staged_dir(out) as stage:
        with rendering_in_parallel():  # every PNG written before the stage is moved in
            t0 = time.perf_counter()
            drawn = FigureSet(stage / "figures", stage, runs_on, plan)  # each part's figures
            repro = reproduction.reproduce(runs_on, plan, progress, ready=drawn.add)
            info = RunInfo(command_line(args), args.rig, args.plant_rig, bool(args.quick),
                           time.perf_counter() - t0)
            data = write_report(repro, stage, info, drawn)
    table = summary_text(repro)
    if args.json:
        print(json.dumps(data, indent=2, ensure_ascii=False))
        print(table, file=sys.stderr)
    else:
        print(table)
        print(
            f"\nwrote {out / 'report.html'}, {out / 'report.md'}, {out / 'claims.json'} "
            f"({info.elapsed:.1f} s)"
        )
    return 0


def _rig_and_files(args: argparse.Namespace) -> tuple[Any, tuple]:
    """The nominal rig and the controllers of ``--controller-file``: the files' rig (they
    must share one, and ``--rig``/``--z0``, if given, must give it), or ``--rig``."""
    loaded = [controller_file(path, args) for path in args.controller_file]
    if not loaded:
        return rig_from_args(args), ()
    for other in loaded[1:]:
        if other.rig != loaded[0].rig:
            raise MaglevError(
                f"--controller-file {other.path} was designed on another rig than "
                f"{loaded[0].path}; a reproduction has one nominal rig"
            )
    names = [f.controller.name for f in loaded]
    for name in names:
        if names.count(name) > 1:
            raise MaglevError(f"--controller-file: two files hold a {name!r} controller")
    return loaded[0].rig, tuple(f.controller for f in loaded)


def command_line(args: argparse.Namespace) -> str:
    """The command as a user would type it again (without ``--out`` and ``--json``)."""
    words = ["maglev", "reproduce"]
    if args.quick:
        words.append("--quick")
    for option in ("rig", "plant_rig", "z0"):
        if getattr(args, option, None) is not None:
            words += [f"--{option.replace('_', '-')}", str(getattr(args, option))]
    for spec in args.spec:
        words += ["--spec", spec]
    for path in args.controller_file:
        words += ["--controller-file", str(path)]
    return shlex.join(words)
