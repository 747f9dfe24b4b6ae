"""``maglev simulate``: one scenario on the simulated rig; writes the trajectory and a plot.

An unstable run is a result, not an error: the outcome is printed and the exit status
is 0. Bad input (an unknown controller, a set-point outside the stops, a negative
duration, a malformed ``MM@S``, a bad rig file or ``--spec``) is one line on stderr and
exit status 2.

With its design in the design cache, a call loads no python-control; so the metrics
table's python-control cross-check of the settling time is ``n/a`` here (``maglev
reproduce`` gives it for the paper's step responses).
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from maglevkit import memory
from maglevkit.atomic import staged_dir
from maglevkit.commands.options import add_run_options, output_path, run_options
from maglevkit.errors import MaglevError

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_AT = re.compile(rf"^\s*({_NUMBER})\s*@\s*({_NUMBER})\s*$")

#: The most points per curve of the plot (and its CSV): a longer run is thinned
#: (``report.figures.plot_samples`` keeps the events); the trajectory file keeps every sample.
PLOT_POINTS = 20_000

#: What drawing the plot and writing the files add to the simulation's peak, bytes
#: (Matplotlib and the blocks of rows; about 35 MB measured).
OUTPUT_BYTES = 64 * memory.MB

#: The events ``--spike``, ``--force-impulse`` and ``--added-mass`` describe:
#: option -> (the form shown in messages, the factor from the typed unit to SI).
EVENT_FORMS: dict[str, tuple[str, float]] = {
    "--spike": ("MM@S", 1e-3),
    "--force-impulse": ("NS@S", 1.0),
    "--added-mass": ("G@S", 1e-3),
}


def parse_at(option: str, text: str, duration: float) -> tuple[float, float]:
    """Parse ``VALUE@TIME`` for ``option`` into ``(time s, value SI)``.

    Parameters
    ----------
    option : str
        One of :data:`EVENT_FORMS` (it fixes the unit: mm, N s or g).
    text : str
        What the user typed, e.g. ``"3@5"``.
    duration : float
        The run's length, s: the time must lie in [0, duration].

    Returns
    -------
    (time, value) : tuple of float
        The time in s and the value in SI units (m, N s, kg).

    Raises
    ------
    MaglevError
        When the text is malformed or the time is outside the run.
    """
    # lazy: CLI start-up time (NumPy)
    from maglevkit.validate import in_range

    form, scale = EVENT_FORMS[option]
    m = _AT.match(text)
    if not m:
        raise MaglevError(f"{option} must be {form}, e.g. 3@5; got {text!r}")
    value, time = float(m.group(1)), float(m.group(2))
    in_range(f"{option} time", time, 0.0, duration, "s")
    return time, value * scale


def add_parser(subparsers) -> None:
    """Register ``maglev simulate``."""
    p = subparsers.add_parser(
        "simulate",
        help="run one scenario and write its trajectory and a plot",
        description="Run one scenario on the simulated rig; write the trajectory and a plot, "
        "print the metrics and the outcome.",
    )
    add_run_options(p, default_duration="8")
    for option, (form, _) in EVENT_FORMS.items():
        what = {
            "--spike": "a one-sample spike of MM mm on the measured position at S s",
            "--force-impulse": "a force impulse of NS N*s on the magnet at S s",
            "--added-mass": "G g of extra load from S s on (0 = from the start)",
        }[option]
        p.add_argument(option, action="append", default=[], metavar=form, help=what)
    p.add_argument("--seed", default="0", metavar="N", help="noise seed (default 0)")
    p.add_argument("--out", default="maglev-results/simulate", metavar="DIR")
    p.add_argument("--format", default="csv", choices=("csv", "npz", "mat"))
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate the options, run the scenario, write the files, print the summary."""
    # lazy: CLI start-up time
    from maglevkit.experiments.single import single_run
    from maglevkit.sim.engine import sample_bytes
    from maglevkit.sim.scenario import sample_index
    from maglevkit.validate import integer

    opts = run_options(args)
    rig, setpoint, duration = opts.plant_or_rig, opts.setpoint_mm, opts.duration
    seed = integer("--seed", _int(args.seed), minimum=0)
    events = {
        option: [parse_at(option, text, duration) for text in getattr(args, _dest(option))]
        for option in EVENT_FORMS
    }
    out = output_path("--out", args.out, "dir")
    if duration <= rig.control_start:
        raise MaglevError(
            f"--duration must exceed the rig's control start {rig.control_start:g} s; "
            f"got {duration:g} s"
        )
    controller = opts.build_controller()
    n_t = sample_index(duration, rig.sample_time) + 1
    memory.require(
        f"a {duration:g} s simulation ({n_t:,} samples)",
        sample_bytes(1, n_t) + OUTPUT_BYTES,
        opts.memory_budget,
        "shorten --duration or raise --memory-budget MB",
    )
    traj = single_run(
        rig,
        controller,
        setpoint * 1e-3,
        duration,
        spikes=events["--spike"],
        force_impulses=events["--force-impulse"],
        mass_steps=events["--added-mass"],
        seed=seed,
        design_rig=None if opts.plant is None else opts.rig,
        memory_budget=opts.memory_budget,
    )
    # lazy: CLI start-up time
    from maglevkit.report import figures as F
    from maglevkit.report.markdown import table_markdown
    from maglevkit.report.tables import metrics_rows, metrics_table

    stem = run_stem(args, opts.stem, events, seed, setpoint)
    label = f"{opts.label}, {setpoint:g} mm"
    runs = [(label, traj)]
    events_at = [time for option in EVENT_FORMS for time, _ in events[option]]
    keep = F.plot_samples(traj.time, max_points=PLOT_POINTS, events=events_at)
    panels = F.trajectory_panels(label, runs, keep=keep)
    data_path, png = out / f"{stem}.{args.format}", out / f"{stem}-plot.png"
    with staged_dir(out) as stage:  # the three files appear at once
        traj.save(stage / data_path.name)
        _, csv = F.write_figure(stage / png.name, panels)
    rows = metrics_rows("simulate", opts.label, [f"{setpoint:g} mm"], traj)
    print(table_markdown(metrics_table(rows)))
    if opts.plant is not None:
        print(f"controller designed on {opts.designed_on}; plant: {args.plant_rig}")
    print(f"outcome: {traj.outcome[0]}")
    print(f"wrote {data_path} and {png} ({csv.name} beside it)")
    return 0


#: How :func:`run_stem` names each event in a file name: option -> (tag, unit, SI -> unit).
_EVENT_TAGS = {
    "--spike": ("spike", "mm", 1e3),
    "--force-impulse": ("impulse", "Ns", 1.0),
    "--added-mass": ("mass", "g", 1e3),
}


def run_stem(
    args: argparse.Namespace, controller: str, events: dict, seed: int, setpoint_mm: float
) -> str:
    """The output files' stem: what was simulated, so different runs do not overwrite.

    ``<controller>-<set-point>mm`` (``controller``: the controller's part, e.g. ``pd`` or
    ``c-DIR``), then each event as ``-spike3mm@5s``, ``-impulse-0.0005Ns@5s``
    or ``-mass2.2g@0s``, then ``-seed<N>`` when it is not 0, and ``-rig-<stem>`` /
    ``-plant-<stem>`` for the rig files.
    """
    parts = [f"{controller}-{setpoint_mm:g}mm"]
    for option, (tag, unit, scale) in _EVENT_TAGS.items():
        parts += [f"{tag}{value * scale:g}{unit}@{time:g}s" for time, value in events[option]]
    if seed:
        parts.append(f"seed{seed}")
    for name in ("rig", "plant_rig"):
        path = getattr(args, name, None)
        if path:
            parts.append(f"{name.replace('_rig', '')}-{Path(path).stem}")
    return "-".join(parts)


def _dest(option: str) -> str:
    return option.lstrip("-").replace("-", "_")


def _int(text: str) -> int | str:
    try:
        return int(text)
    except ValueError:
        return text
