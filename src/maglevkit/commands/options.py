"""Options shared by the commands that run one controller: parsing and checking, in mm and s.

``maglev simulate`` and ``maglev run`` both take ``--controller``, ``--setpoint MM``,
``--duration S`` and ``--rig RIG.toml``; this module registers and checks them once.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

from maglevkit.errors import MaglevError
from maglevkit.validate import in_range, positive

#: The controllers a user can name (the keys of ``control.design.default_controllers``).
CONTROLLER_HELP = (
    "pd, mpd, tdc (the paper's TDC), tdc-obs-rate (TDC on the observer's velocity rate) "
    "or tdc-fd (TDC on a filtered difference)"
)


def number(option: str, text: str) -> float:
    """``text`` as a float, or a :class:`MaglevError` naming ``option``."""
    try:
        return float(text)
    except ValueError:
        raise MaglevError(f"{option} must be a number; got {text!r}") from None


def add_run_options(p: argparse.ArgumentParser, default_duration: str) -> None:
    """Register ``--controller``, ``--setpoint``, ``--duration`` and ``--rig`` on ``p``."""
    p.add_argument("--controller", required=True, help=CONTROLLER_HELP)
    p.add_argument("--setpoint", required=True, metavar="MM", help="set-point, mm above rest")
    p.add_argument(
        "--duration",
        default=default_duration,
        metavar="S",
        help=f"run length, s (default {default_duration})",
    )
    p.add_argument("--rig", metavar="RIG.toml", help="rig parameters (default: the paper's)")


@dataclass(frozen=True)
class RunOptions:
    """The checked common options: the rig, a controller name, set-point mm, duration s."""

    rig: Any
    controller: str
    setpoint_mm: float
    duration: float

    @property
    def setpoint(self) -> float:
        """The set-point, m."""
        return self.setpoint_mm * 1e-3


def run_options(args: argparse.Namespace) -> RunOptions:
    """Check the options of :func:`add_run_options`; the set-point must lie within the stops."""
    from maglevkit.experiments.paper import ALL_CONTROLLERS, load_rig

    if args.controller not in ALL_CONTROLLERS:
        raise MaglevError(
            f"--controller must be one of {', '.join(ALL_CONTROLLERS)}; got {args.controller!r}"
        )
    rig = load_rig(args.rig)
    lo_mm, top_mm = rig.stops.z_min * 1e3, rig.stops.z_max * 1e3
    setpoint = in_range("--setpoint", number("--setpoint", args.setpoint), lo_mm, top_mm, "mm")
    duration = positive("--duration", number("--duration", args.duration))
    return RunOptions(rig, args.controller, setpoint, duration)
