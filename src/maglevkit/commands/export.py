"""``maglev export``: a designed controller as C99 (``maglev_controller.h`` and ``.c``).

The controller is designed on the rig (default: the paper's) from the specifications, as
``maglev design`` prints it, or read from a controller file (``--controller-file``, which
``maglev design --controller NAME --out FILE`` writes); the C computes what its Numba
kernel computes (docs/firmware.md).
"""

from __future__ import annotations

import argparse

from maglevkit.atomic import staged_dir, write_text
from maglevkit.commands.options import (
    CONTROLLER_HELP,
    add_controller_file_option,
    add_rig_option,
    add_spec_option,
    designed_controller,
    output_path,
)

#: The firmware's rig headers that ``--board`` writes.
RIG_HEADER, FIXED_HEADER = "maglev_rig.h", "maglev_fixed.h"


def add_parser(subparsers) -> None:
    """Register ``maglev export``."""
    p = subparsers.add_parser(
        "export",
        help="write a designed controller as C99 for firmware or SIL",
        description="Design a controller on the rig (default: the paper's) and write it as "
        "C99: DIR/maglev_controller.h (the mc_state struct, mc_reset, mc_update) and "
        "DIR/maglev_controller.c (every gain a named constant with its unit and source). No "
        "dynamic memory, nothing from libc beyond <math.h>. Load it back with "
        "--controller c:DIR on simulate and run.",
    )
    p.add_argument("--controller", help=CONTROLLER_HELP.split("; or c:")[0])
    add_controller_file_option(p)
    add_rig_option(p)
    add_spec_option(p)
    p.add_argument(
        "--precision",
        default="double",
        choices=("double", "float", "fixed"),
        help="the type of mc_real (default double; float for a microcontroller), or fixed: "
        "int32 arithmetic in Q formats from the rig's ranges, with mc_update_q for firmware "
        "(the paper's five laws)",
    )
    p.add_argument(
        "--board",
        action="store_true",
        help="also write DIR/maglev_rig.h for the firmware: the rig's converters, calibration, "
        "amplifier scaling and safety limits, and with --precision fixed DIR/maglev_fixed.h, "
        "the positions and D/A scaling in the export's formats (docs/firmware.md)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="directory to write into")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Design, export, write, print the paths."""
    # lazy: CLI start-up time
    from maglevkit.export import export_c  # lazy: Numba and the C tool chain (startup)

    out = output_path("--out", args.out, "dir")
    ctrl, rig, design_specs, label = designed_controller(args)
    exported = export_c(
        ctrl, precision=args.precision, rig_label=label, specs=design_specs, rig=rig
    )
    boards = {}
    if args.board:
        # lazy: CLI start-up time
        from maglevkit.firmware.fixed_header import fixed_rig_header
        from maglevkit.firmware.header import rig_header

        boards[RIG_HEADER] = rig_header(rig, label)  # checked before anything is written
        if args.precision == "fixed":
            boards[FIXED_HEADER] = fixed_rig_header(ctrl, rig, label)
    with staged_dir(out) as stage:  # the C files appear at once
        header, source = exported.write(stage)
        for name, text in boards.items():
            write_text(stage / name, text)
    print(f"wrote {out / header.name} and {out / source.name} ({ctrl.name}, {args.precision})")
    for name in boards:
        print(f"wrote {out / name}")
    return 0
