"""``maglev replay``: a measured run against the model, on the same scenario and times.

The log is ``maglev run --out``'s CSV or any CSV of the layout in ``docs/replay.md``
(:mod:`maglevkit.experiments.replay`). The controller is the one the log names, or
``--controller-file``'s; its software (calibration, volts per ampere) is the controller
file's rig, else ``--rig``'s. The model of the plant is ``--rig`` (default: the
controller file's rig, else the paper's). Prints the metrics of both runs, the RMS and
largest differences against their noise floors and, when a difference is beyond what
noise and quantization explain, the rig keys most likely at fault and the ``maglev
identify`` command that fits them. A flagged difference is a result: exit status 0.
Bad input is one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse

from maglevkit.atomic import staged_dir
from maglevkit.commands.options import add_controller_file_option, output_path

#: The files ``--out DIR`` holds.
FIGURE, PAGE = "replay.png", "replay.md"


def add_parser(subparsers) -> None:
    """Register ``maglev replay``."""
    p = subparsers.add_parser(
        "replay",
        help="replay a measured run on the model and compare them",
        description="Run the logged scenario (set-points, controller, control start) on the "
        "rig model through the real-time loop, with the logged read and write times (jitter "
        "and skipped samples replayed); print both runs' metrics and their differences "
        "against the noise floor the model's own noise gives; flag a larger difference and "
        "name the rig keys most likely at fault (docs/replay.md).",
    )
    p.add_argument("--log", required=True, metavar="RUN.csv",
                   help="the run log: maglev run --out, or a CSV with t (s), reading, "
                   "reference (m) and command (A) columns (docs/replay.md)")
    p.add_argument("--rig", metavar="RIG.toml",
                   help="the model of the plant (default: the controller file's rig, else "
                   "the paper's); also the software's rig without --controller-file")
    add_controller_file_option(p)
    p.add_argument("--out", metavar="DIR",
                   help="write replay.png (the overlay, its CSV beside it) and replay.md "
                   "(the tables) to DIR")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Read, replay, print, write."""
    # lazy: CLI start-up time
    from maglevkit.control.controller_file import load_controller
    from maglevkit.experiments.catalog import load_rig
    from maglevkit.experiments.replay import load_run, logged_controller, replay
    from maglevkit.report import replay as R
    from maglevkit.report.figures import write_figure
    from maglevkit.report.markdown import table_markdown, write_markdown

    out = output_path("--out", args.out, "dir") if args.out else None
    loaded = load_controller(args.controller_file) if args.controller_file else None
    plant = load_rig(args.rig) if args.rig or loaded is None else loaded.rig
    software = plant if loaded is None else loaded.rig
    log = load_run(args.log, software)
    controller = logged_controller(log) if loaded is None else loaded.controller
    result = replay(log, controller, software, plant)
    model = args.rig or (f"{args.controller_file} (its rig)" if loaded else "the paper rig")
    print(f"log {args.log}: {log.time.size} samples ({log.missed} skipped), "
          f"controller {controller.name}, control start {log.control_start:g} s; model: {model}")
    print(table_markdown(R.metrics_table(result)))
    print(table_markdown(R.differences_table(result)))
    print(R.verdict(result))
    hint = R.identify_hint(result, args.log, args.rig) if result.suspects else ""
    if result.suspects:
        print("the rig keys most likely at fault:")
        print(table_markdown(R.suspects_table(result)))
        print(f"fit them: {hint}")
    if out is not None:
        with staged_dir(out) as stage:
            _, csv = write_figure(stage / FIGURE, R.replay_panels(result))
            write_markdown(stage / PAGE, R.replay_document(result, FIGURE, hint))
        print(f"wrote {out / FIGURE} ({csv.name} beside it) and {out / PAGE}")
    return 0
