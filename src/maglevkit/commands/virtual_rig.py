"""``maglev virtual-rig``: the emulated board and the plant behind a serial port.

Builds the ATmega328P firmware with the exported controller, runs it in simavr in lockstep
with the plant, paced to the wall clock, and prints the pseudo-terminal to pass to
``maglev run --driver serial:PATH``. Ctrl-C (or SIGTERM) stops it.
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile

from maglevkit.commands.options import add_board_options, board_design


def add_parser(subparsers) -> None:
    """Register ``maglev virtual-rig``."""
    p = subparsers.add_parser(
        "virtual-rig",
        help="serve the emulated board and plant on a serial port (no hardware needed)",
        description="Start the ATmega328P firmware in simavr, in closed loop with the plant, "
        "paced to the wall clock, and print a serial port path. Then, in another shell: "
        "maglev run --driver serial:PATH --mode onboard|host --controller NAME --setpoint MM "
        "--rig firmware/rigs/paper-board.toml. The firmware runs the controller it was built "
        "with in onboard mode and does I/O only in host mode.",
    )
    add_board_options(p, controller_default="pd")
    p.add_argument("--seconds", metavar="S", help="serve S s of emulated time, then stop")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build, serve, print the port."""
    # lazy: CLI start-up time
    from maglevkit.firmware.virtual import VirtualRig
    from maglevkit.validate import parse_number, positive

    rig, path, design_specs, ctrl = board_design(args)
    seconds = (
        None
        if args.seconds is None
        else positive("--seconds", parse_number("--seconds", args.seconds))
    )
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    with tempfile.TemporaryDirectory(prefix="maglev-virtual-rig-") as tmp:
        with VirtualRig(rig, ctrl, tmp, rig_label=path, specs=design_specs) as vr:
            print(f"serial port: {vr.port}", flush=True)
            print(
                f"firmware: {args.controller} on an emulated ATmega328P (16 MHz, simavr), "
                f"rig {path}",
                flush=True,
            )
            vr.serve(seconds)
    return 0
