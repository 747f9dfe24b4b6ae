"""``maglev rig``: print the default rig as TOML, or write it to a file."""

from __future__ import annotations

import argparse

from maglevkit.commands.options import output_path


def add_parser(subparsers) -> None:
    """Register ``maglev rig``."""
    p = subparsers.add_parser(
        "rig",
        help="print the default rig (paper values and documented defaults) as TOML",
        description="Print the default rig as TOML (SI units, each key commented). "
        "Edit the file and load it with Rig.from_toml.",
    )
    p.add_argument("--out", metavar="FILE", help="write the TOML to FILE instead of stdout")
    p.add_argument(
        "--ideal", action="store_true", help="the rig with ideal instruments (Rig.ideal())"
    )
    p.set_defaults(func=run, compiles=False)  # no kernel, no design


def run(args: argparse.Namespace) -> int:
    """Print or write the rig; return the exit status."""
    # lazy: CLI start-up time
    from maglevkit.plant import Rig

    rig = Rig.ideal() if args.ideal else Rig.paper()
    if args.out:
        print(f"wrote {rig.to_toml(output_path('--out', args.out, 'file'))}")
    else:
        print(rig.to_toml_string(), end="")
    return 0
