"""``maglev pil``: the ATmega328P firmware in simavr, in lockstep with the plant, against SIL.

Builds the firmware with the fixed-point export of the designed controller (``--precision
float`` for the float one; on the board's rig,
``firmware/rigs/paper-board.toml`` by default, with its sensor noise off so the two runs
are comparable), runs it cycle-accurately in closed loop with the plant, and compares the
true position with the SIL run of the same exported C (``docs/firmware.md``).
"""

from __future__ import annotations

import argparse
import json

from maglevkit.commands.options import add_board_options, board_design
from maglevkit.errors import MaglevError


def add_parser(subparsers) -> None:
    """Register ``maglev pil``."""
    p = subparsers.add_parser(
        "pil",
        help="run the firmware on an emulated ATmega328P against the plant (PIL)",
        description="Processor in the loop: build the ATmega328P firmware with the exported "
        "controller, run it in simavr (cycle-accurate) in lockstep with the plant for a "
        "set-point step, and compare the true position with the SIL run of the same C. "
        "Prints the largest difference, the bound (one A/D code of position, more for a "
        "compensated rig or the no-delay mode: docs/firmware.md), the cycles "
        "per update measured by the emulator (us at 16 MHz) and the overruns.",
    )
    add_board_options(p)
    p.add_argument("--duration", default="2", metavar="S", help="emulated time, s (default 2)")
    p.add_argument("--setpoint", default="1.5", metavar="MM", help="set-point, mm (default 1.5)")
    p.add_argument(
        "--precision",
        choices=("fixed", "float"),
        help="the export the firmware runs (default as the AVR build: fixed for pd, mpd, "
        "tdc, tdc-obs-rate and tdc-fd, float for the others)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check the options, run PIL, print the result."""
    # lazy: CLI start-up time
    from maglevkit.firmware.pil import pil
    from maglevkit.validate import parse_number, positive

    duration = positive("--duration", parse_number("--duration", args.duration))
    rig, path, design_specs, ctrl = board_design(args)
    rig = rig.with_(**{"sensor.noise_std": 0.0})  # so that PIL and SIL can agree exactly
    lo, hi = rig.stops.z_min * 1e3, rig.stops.z_max * 1e3
    setpoint = parse_number("--setpoint", args.setpoint)
    if not lo < setpoint < hi:
        raise MaglevError(f"--setpoint must lie in ({lo:g}, {hi:g}) mm; got {args.setpoint!r}")
    result = pil(
        rig,
        ctrl,
        duration=duration,
        setpoint=setpoint * 1e-3,
        rig_label=path,
        specs=design_specs,
        precision=args.precision,
    )
    out = result.summary()
    if args.json:
        print(json.dumps(out))
    else:
        c, us = out["cycles_per_update"], out["us_per_update_at_16MHz"]
        print(
            f"PIL {args.controller} ({out['precision']}) on the emulated ATmega328P (simavr, "
            f"16 MHz), {duration:g} s"
        )
        print(
            f"largest |z_PIL - z_SIL|: {out['max_abs_dz_m'] * 1e6:.3f} um "
            f"(bound: {out['bound_m'] * 1e6:.3f} um)"
        )
        print(
            f"cycles per update: min {c['min']}, mean {c['mean']:.0f}, max {c['max']} "
            f"({us['min']:.1f} / {us['mean']:.1f} / {us['max']:.1f} us at 16 MHz)"
        )
        print(f"overruns: {out['overruns']}; the board stopped: {out['stop_reason']}")
    return 0 if out["max_abs_dz_m"] <= out["bound_m"] and out["stop_reason"] == "completed" else 1
