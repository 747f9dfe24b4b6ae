"""``maglev design``: the designed gains, closed-loop poles and stability margins.

The gains follow from the specifications (:class:`maglevkit.control.design.Specs`, each
default or set with ``--spec NAME=VALUE``) on the rig's linearization at its ``design_z0``
(``--z0`` overrides it). The margins print in dB and degrees; a loop whose margins are below
:data:`maglevkit.control.design.MARGIN_FLOOR` prints a warning instead of a plain "stable".
``--plot DIR`` writes each loop's Bode plot and pole-zero map. ``--controller NAME`` prints
that controller only, and with ``--out FILE.toml`` saves it as a controller file
(:mod:`maglevkit.control.controller_file`), which ``--controller-file`` loads.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from maglevkit.commands.options import add_rig_option, add_spec_option, rig_from_args, specs
from maglevkit.errors import MaglevError


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``maglev design``."""
    p = subparsers.add_parser(
        "design",
        help="print the designed gains, closed-loop poles and margins",
        description="Design every controller on the sampled-data linearized loop of the "
        "rig (default: the paper's) from the specifications (each default, or set by --spec) "
        "and print the gains (with units), the closed-loop poles (z and s planes) and the "
        "stability margins at the plant input.",
    )
    add_rig_option(p)
    add_spec_option(p)
    p.add_argument(
        "--plot",
        metavar="DIR",
        help="write each loop's Bode plot and closed-loop pole-zero map (PNG + CSV) into DIR",
    )
    p.add_argument(
        "--controller",
        metavar="NAME",
        help="only this controller: pd, mpd, tdc, tdc-obs-rate, tdc-fd, pid, gain-scheduled, "
        "feedback-linearization, sliding-mode or lqg",
    )
    p.add_argument(
        "--out",
        metavar="FILE.toml",
        help="save the --controller as a controller file (law, gains with units and their "
        "specifications, the rig): load it with --controller-file on simulate, run, "
        "reproduce and export",
    )
    p.set_defaults(func=run)


def _pole(z: complex, s: complex) -> str:
    s_text = "-inf (z = 0)" if not math.isfinite(s.real) else f"{s.real:+.4g}{s.imag:+.4g}j"
    return f"    z = {z.real:+.6f}{z.imag:+.6f}j   s = {s_text} rad/s"


def run(args: argparse.Namespace) -> int:
    """Print the design of ``args.rig`` for ``args.spec`` at its ``design_z0`` or ``--z0``."""
    # lazy: CLI start-up time
    from maglevkit.control.controller_file import write_controller  # lazy: Numba (startup)
    from maglevkit.control.design import Specs  # lazy: python-control (startup)
    from maglevkit.experiments.paper import full_design
    from maglevkit.report.tables import decibels, design_floor_text  # lazy: NumPy (startup)

    if args.out is not None and args.controller is None:
        raise MaglevError("--out saves one controller: give --controller NAME with it")
    rig = rig_from_args(args)
    design_specs = specs(args)
    d = full_design(rig, design_specs)
    if args.controller in d.unavailable:
        raise MaglevError(f"--controller {args.controller}: {d.unavailable[args.controller]}")
    if args.controller is not None and args.controller not in d.loops:
        raise MaglevError(
            f"--controller must be one of {', '.join(d.loops)}; got {args.controller!r}"
        )
    print(f"operating point z0 = {d.z0 * 1e3:g} mm, i0 = {d.i0:.4f} A, Ts = {d.sample_time:g} s")
    print(f"plant: a = K_z/m = {d.a:.2f} 1/s^2, b = K_i/m = {d.b:.3f} m/(s^2 A)")
    print(f"open-loop poles: +/-{d.open_loop_pole:.2f} rad/s (unstable)")
    for name, value in d.specs.changed().items():
        print(f"specification {name} = {value} (default {getattr(Specs(), name)})")
    for name, loop in d.loops.items():
        if args.controller is not None and name != args.controller:
            continue
        shortfalls = loop.warnings()
        if not loop.stable:
            state = "UNSTABLE closed loop"
        elif shortfalls:
            state = "stable closed loop, but with margins below the floor"
        else:
            state = "stable closed loop"
        linearized = "" if loop.about is None else (
            f" (linearized about its steady state at z0 = {d.z0 * 1e3:g} mm)"
        )
        print(f"\n[{name}] {state}{linearized}")
        for key, (value, unit) in loop.gains.items():
            print(f"  {key} = {value:.6g} {unit}".rstrip())
        m = loop.margins
        print(
            f"  margins: gain {decibels(m.gain_upper)} up (x{m.gain_upper:.3g}), "
            f"{decibels(m.gain_lower)} down (x{m.gain_lower:.3g}); "
            f"phase {m.phase:.3g} deg at {m.crossover:.4g} rad/s"
        )
        if shortfalls:
            print(f"  WARNING: below the margin floor ({design_floor_text()}): "
                  + "; ".join(shortfalls))
        print("  closed-loop poles:")
        for z, s in zip(loop.poles_z, loop.poles_s, strict=True):
            print(_pole(z, s))
    for name, reason in d.unavailable.items():
        if args.controller is None:
            print(f"\n[{name}] not designed: {reason}")
    if args.plot:
        # lazy: CLI start-up time
        from maglevkit.report.design_plots import write_design_plots

        written = write_design_plots(d, Path(args.plot))
        print(f"\nwrote {len(written)} plots into {args.plot} (a CSV beside each)")
    if args.out is not None:
        loop = d.loops[args.controller]
        path = write_controller(args.out, loop.controller, rig, design_specs, loop.sources)
        print(f"\nwrote {path} ({args.controller}; load it with --controller-file)")
    return 0
