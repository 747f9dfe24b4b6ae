"""``maglev sweep``: one controller over a grid of plant keys and design specs.

Writes ``sweep.csv`` (one row per grid point: the grid values, the outcome, whether the hold
rule holds, the metrics), ``sweep.parquet`` too where pyarrow is installed, and for a
two-key grid ``sweep-map.png`` with its CSV (the hold rule's tracking error over the grid).
A grid whose rows would not fit in ``--memory-budget`` is refused before anything runs.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import io
import sys

from maglevkit.atomic import staged_dir, write_text
from maglevkit.commands.compare import SCHEDULER_HELP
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
from maglevkit.memory import BUDGET_MB


def add_parser(subparsers) -> None:
    """Register ``maglev sweep``."""
    p = subparsers.add_parser(
        "sweep",
        help="run one controller over a grid of plant keys and design specs",
        description="Run one controller at every point of a grid (KEY=LO:HI:N axes: a rig "
        "key of the plant, or spec.NAME, a design specification) and write one row of "
        "metrics and the outcome per point (CSV, and Parquet where pyarrow is installed), "
        "with a heatmap for a two-key grid.",
    )
    p.add_argument("--controller", required=True, help="the controller's name (see simulate)")
    p.add_argument("--grid", action="append", required=True, metavar="KEY=LO:HI:N",
                   help="a grid axis: N values from LO to HI of a rig key of the plant (in the "
                   "rig file's units, e.g. mass=5e-3:9e-3:5), of spec.NAME, or of setpoint "
                   "(mm); repeatable")
    p.add_argument("--setpoint", default="1.5", metavar="MM", help="set-point, mm (default 1.5)")
    add_rig_option(p)
    add_plant_rig_option(p)
    add_spec_option(p)
    p.add_argument("--out", default="maglev-results/sweep", metavar="DIR",
                   help="output directory (default maglev-results/sweep)")
    p.add_argument("--scheduler", metavar="local|tcp://HOST:PORT", help=SCHEDULER_HELP)
    p.add_argument("--memory-budget", default=str(BUDGET_MB), metavar="MB",
                   help=f"the most memory the process may use, MB (default {BUDGET_MB})")
    p.set_defaults(func=run)


def rows_csv(result) -> str:
    """The sweep's rows as CSV text: the grid keys, outcome, held, the metrics with units."""
    # lazy: CLI start-up time
    from maglevkit.experiments.sweep import METRICS

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*(a.key for a in result.axes), "outcome", "held",
                *(f"{m}_{unit}" for m, unit, _ in METRICS)])
    for k in range(len(result.outcome)):
        w.writerow([*(repr(float(result.values[a.key][k])) for a in result.axes),
                    result.outcome[k], int(result.held[k]),
                    *(repr(float(result.metrics[m][k] * f)) for m, _, f in METRICS)])
    return buf.getvalue()


def _parquet(path, result) -> bool:
    """Write the rows as Parquet if pyarrow is installed; whether it was."""
    if importlib.util.find_spec("pyarrow") is None:
        return False
    # lazy: optional (pyarrow); CLI start-up time
    import pyarrow as pa
    import pyarrow.parquet as pq

    # lazy: CLI start-up time
    from maglevkit.experiments.sweep import METRICS

    table = {a.key: result.values[a.key] for a in result.axes}
    table.update({"outcome": result.outcome.astype(str), "held": result.held})
    table.update({f"{m}_{u}": result.metrics[m] * f for m, u, f in METRICS})
    pq.write_table(pa.table(table), path)
    return True


def run(args: argparse.Namespace) -> int:
    """Check the options and the grid's size, run the grid, write the rows and the map."""
    # lazy: CLI start-up time (Numba, dask, matplotlib)
    from maglevkit.experiments import sweep as grid
    from maglevkit.experiments.paper import CHOICES
    from maglevkit.experiments.runner import runner
    from maglevkit.report.compare import write_heatmap
    from maglevkit.validate import in_range, parse_number, positive

    if args.controller not in CHOICES:
        raise MaglevError(
            f"--controller must be one of {', '.join(CHOICES)}; got {args.controller!r}"
        )
    axes = [grid.parse_axis(text) for text in args.grid]
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise MaglevError(f"--grid names a key twice: {', '.join(keys)}")
    budget = positive("--memory-budget", parse_number("--memory-budget", args.memory_budget))
    grid.check_budget(axes, budget)
    rig = rig_from_args(args)
    plant = plant_rig(args, rig)
    stops = (rig if plant is None else plant).stops
    setpoint = in_range("--setpoint", parse_number("--setpoint", args.setpoint),
                        stops.z_min * 1e3, stops.z_max * 1e3, "mm")
    design_specs = specs(args)
    grid.check_axes(axes, rig, plant, design_specs)
    out = output_path("--out", args.out, "dir")
    with runner(args.scheduler) as where:
        print(f"running {grid.grid_size(axes):,} points over {len(axes)} keys ({where.name})",
              file=sys.stderr)
        result = grid.sweep(args.controller, axes, setpoint * 1e-3, rig, plant, design_specs, where)
    with staged_dir(out) as stage:
        write_text(stage / "sweep.csv", rows_csv(result))
        parquet = _parquet(stage / "sweep.parquet", result)
        if len(axes) == 2:
            write_heatmap(stage / "sweep-map.png", grid.tracking_map(result))
    held = int(result.held.sum())
    print(f"{args.controller}: {len(result.outcome)} points, {held} held "
          f"({result.run_samples:,} run-samples)")
    extra = (" and sweep.parquet" if parquet else "") + (
        " and sweep-map.png (CSV beside)" if len(axes) == 2 else "")
    print(f"wrote {out}/sweep.csv{extra}")
    return 0
