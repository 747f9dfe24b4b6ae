"""The ``maglev`` command: a thin shell over the library. No physics lives here.

Each subcommand is a module ``maglevkit.commands.<name>`` with ``add_parser(subparsers)``,
which registers its parser and sets ``func`` to a callable ``(args) -> int``, the exit
status (:mod:`maglevkit.exits`):

- 0: done (``maglev run``: completed);
- 2: a user's mistake (a :class:`MaglevError` or a usage error): one line on stderr, with
  nothing written and nothing energized;
- 3: ``maglev run`` ended on a safety stop;
- 130: SIGINT (Ctrl-C); 143: SIGTERM. Both unwind the command the same way, so
  temporary files are removed and a driver is left at 0 A and closed.

Numeric options take negative values as typed (``--window -1:5``).
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
from typing import Any

from maglevkit import __version__, exits, signals
from maglevkit.errors import MaglevError

#: Subcommands in the order ``maglev --help`` lists them.
COMMANDS: list[str] = [
    "forces", "rig", "design", "simulate", "reproduce", "run", "identify", "replay", "export",
    "pil", "virtual-rig", "compare", "sweep",
]

#: An argument that starts like a negative number (``-1``, ``-.5``, ``-1:5``, ``-5e-4@1``)
#: is a value, never an option: no option of ``maglev`` starts with a digit.
_NEGATIVE = re.compile(r"^-\.?\d")


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr, exit status 2, and
    which reads an argument like ``-1:5`` as a value."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE

    def error(self, message: str) -> None:
        self.exit(exits.USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full ``maglev`` argument parser."""
    parser = _Parser(
        prog="maglev",
        description="maglevkit: single-DOF magnetic levitation, from the field to the closed loop.",
    )
    parser.add_argument("--version", action="version", version=f"maglev {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"maglevkit.commands.{name.replace('-', '_')}").add_parser(sub)
    return parser


def _announce_compiling(command: str) -> Any:
    """Print one line on stderr when Numba first compiles in this process: with an empty
    cache (the first call after an install or a code change) that takes a while, once.
    Returns the registered ``numba.core.event.Listener``."""
    # lazy: CLI start-up time (every command but --help imports Numba anyway)
    from numba.core import event

    class Note(event.Listener):
        said = False

        def on_start(self, ev: event.Event) -> None:
            if not Note.said:
                Note.said = True
                print(f"{command}: compiling the numerical kernels once; later calls load "
                      "them from the cache", file=sys.stderr, flush=True)

        def on_end(self, ev: event.Event) -> None:
            pass

    note = Note()
    event.register("numba:compile", note)
    return note


def _keep_designs() -> None:
    """Keep designs on disk between commands (:mod:`maglevkit.control.cache`)."""
    # lazy: CLI start-up time
    from maglevkit.control import cache

    cache.enable()


def main(argv: list[str] | None = None) -> int:
    """Run ``maglev`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    with signals.sigterm_raises():
        return _main(argv)


def _main(argv: list[str] | None) -> int:
    command = "maglev"
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return exits.USAGE
        command = f"maglev {args.command}"
        # The command itself, not a call from Python; a command that neither compiles nor
        # designs (``compiles=False``: ``maglev rig``) loads no Numba for these.
        if argv is None and getattr(args, "compiles", True):
            _announce_compiling(command)
            _keep_designs()
        return int(args.func(args) or 0)
    except MaglevError as exc:
        print(f"{command}: error: {exc}", file=sys.stderr)
        return exits.USAGE
    except FileNotFoundError as exc:  # an input file a user named
        print(f"{command}: error: no such file: {exc.filename}", file=sys.stderr)
        return exits.USAGE
    except KeyboardInterrupt:
        print(f"{command}: interrupted (SIGINT)", file=sys.stderr)
        return exits.SIGINT
    except signals.Terminated:
        print(f"{command}: terminated (SIGTERM)", file=sys.stderr)
        return exits.SIGTERM


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
