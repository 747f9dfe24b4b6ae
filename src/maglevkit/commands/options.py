"""Options shared by the commands: parsing and checking, in mm and s.

``maglev simulate`` and ``maglev run`` both take ``--controller``, ``--setpoint MM``,
``--duration S``, ``--rig RIG.toml``, ``--z0 MM``, ``--plant-rig RIG.toml``, ``--spec
NAME=VALUE`` and ``--memory-budget MB``; ``maglev design`` and ``maglev export`` take
``--rig``, ``--z0`` and ``--spec``, ``maglev reproduce`` those and ``--plant-rig``. This
module registers and checks them once: a command that calls :func:`add_rig_option` gets
``--rig`` and ``--z0``, and :func:`rig_from_args` gives it the rig with ``--z0`` applied.

``--rig`` is the nominal model: every controller is designed on it, at its ``design_z0`` or
at ``--z0``, and its software (the sensor calibration, the volts per ampere of command) is
set up from it. ``--plant-rig`` is the true plant the controllers then run on; without it
the plant is the nominal rig. So ``--plant-rig`` makes a model error, ``--rig`` alone a
redesign.

Output paths are checked by :func:`output_path` before any work starts.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from maglevkit.errors import MaglevError
from maglevkit.memory import BUDGET_MB

#: The controllers a user can name (the keys of ``control.design.default_controllers``).
CONTROLLER_HELP = (
    "pd, mpd, tdc (the paper's TDC), tdc-obs-rate (TDC on the observer's velocity rate), "
    "tdc-fd (TDC on a filtered difference), pid, gain-scheduled, feedback-linearization, "
    "sliding-mode or lqg (docs/control.md); or c:DIR, the C that maglev export wrote to "
    "DIR, compiled with the host's C compiler (software in the loop)"
)

#: The prefix of ``--controller c:DIR``.
C_PREFIX = "c:"


def add_run_options(p: argparse.ArgumentParser, default_duration: str) -> None:
    """Register ``--controller`` or ``--controller-file``, ``--setpoint``, ``--duration``,
    ``--rig``, ``--z0``, ``--plant-rig`` and ``--spec``."""
    p.add_argument("--controller", help=CONTROLLER_HELP + " (or give --controller-file)")
    add_controller_file_option(p)
    p.add_argument("--setpoint", required=True, metavar="MM", help="set-point, mm above rest")
    p.add_argument(
        "--duration",
        default=default_duration,
        metavar="S",
        help=f"run length, s (default {default_duration})",
    )
    add_rig_option(p)
    add_plant_rig_option(p)
    add_spec_option(p)
    p.add_argument(
        "--memory-budget",
        default=str(BUDGET_MB),
        metavar="MB",
        help=f"the most memory the process may use, MB (default {BUDGET_MB}); a longer run "
        "is refused before it starts",
    )


CONTROLLER_FILE_HELP = (
    "a designed controller saved by maglev design --controller NAME --out FILE.toml (edit "
    "its gains freely); it is run as it is, on the rig it was designed on (--rig may be "
    "omitted, or must name the same rig; --plant-rig makes a model error)"
)


def add_controller_file_option(p: argparse.ArgumentParser, repeatable: bool = False) -> None:
    """Register ``--controller-file FILE.toml`` (read by :func:`controller_file`)."""
    if repeatable:
        p.add_argument(
            "--controller-file",
            action="append",
            default=[],
            metavar="FILE.toml",
            help=CONTROLLER_FILE_HELP + "; it replaces the designed controller of its name in "
            "every experiment; repeatable",
        )
    else:
        p.add_argument("--controller-file", metavar="FILE.toml", help=CONTROLLER_FILE_HELP)


def controller_file(path: str, args: argparse.Namespace):
    """The :class:`~maglevkit.control.controller_file.ControllerFile` at ``path``, checked
    against the other options: ``--rig`` and ``--z0``, if given, must give the file's rig.

    Raises
    ------
    MaglevError
        For a bad file (one line naming it and the key), or a ``--rig``/``--z0`` that names
        another rig than the one the controller was designed on.
    """
    # lazy: CLI start-up time
    from maglevkit.control.controller_file import load_controller

    loaded = load_controller(path)
    if (args.rig is not None or getattr(args, "z0", None) is not None) and (
        rig_from_args(args) != loaded.rig
    ):
        raise MaglevError(
            f"--controller-file {path} was designed on another rig than --rig/--z0 give; "
            "omit them (the file holds its rig), or use --plant-rig for a model error"
        )
    return loaded


def designed_controller(args: argparse.Namespace) -> tuple[Any, Any, Any, str]:
    """The controller a design-based command (``export``) works on, from ``--controller
    NAME`` (designed on ``--rig``/``--z0`` with ``--spec``) or ``--controller-file``.

    Returns
    -------
    (controller, rig, specs, label)
        The controller, the rig it was designed on, its specifications, and how to name
        where it came from (a file path, or the rig).

    Raises
    ------
    MaglevError
        For neither or both of ``--controller`` and ``--controller-file``, an unknown name,
        or a bad file.
    """
    # lazy: CLI start-up time
    from maglevkit.experiments.paper import CHOICES, controller_named

    if args.controller_file is not None:
        if args.controller is not None:
            raise MaglevError("give --controller or --controller-file, not both")
        if args.spec:
            raise MaglevError("--spec designs a controller; --controller-file brings one designed")
        loaded = controller_file(args.controller_file, args)
        return loaded.controller, loaded.rig, loaded.specs, f"{args.controller_file} (its rig)"
    if args.controller is None:
        raise MaglevError("--controller or --controller-file is required")
    if args.controller not in CHOICES:
        raise MaglevError(
            f"--controller must be one of {', '.join(CHOICES)}; got {args.controller!r}"
        )
    rig = rig_from_args(args)
    design_specs = specs(args)
    label = args.rig if args.rig else "Rig.paper() (the paper's rig)"
    return controller_named(rig, args.controller, design_specs), rig, design_specs, label


def add_rig_option(p: argparse.ArgumentParser) -> None:
    """Register ``--rig RIG.toml`` and ``--z0 MM`` on ``p`` (read by :func:`rig_from_args`)."""
    p.add_argument(
        "--rig",
        metavar="RIG.toml",
        help="the rig the controllers are designed and set up on (default: the paper's)",
    )
    p.add_argument(
        "--z0",
        metavar="MM",
        help="operating point the controllers are designed at, mm above rest (default: the "
        "rig's design_z0, 1 mm on the paper's rig)",
    )


def rig_from_args(args: argparse.Namespace):
    """The rig of ``--rig`` (default: the paper's), its ``design_z0`` set by ``--z0``.

    Raises
    ------
    MaglevError
        For a bad rig file, or a ``--z0`` that is not a number strictly between the stops.
    FileNotFoundError
        When the rig file does not exist.
    """
    # lazy: CLI start-up time
    from maglevkit.experiments.catalog import load_rig
    from maglevkit.validate import parse_number

    rig = load_rig(args.rig)
    if getattr(args, "z0", None) is None:
        return rig
    lo_mm, hi_mm = rig.stops.z_min * 1e3, rig.stops.z_max * 1e3
    z0_mm = parse_number("--z0", args.z0)
    if not lo_mm < z0_mm < hi_mm:
        raise MaglevError(
            f"--z0 must be a number strictly between the stops ({lo_mm:g}, {hi_mm:g}) mm; "
            f"got {args.z0!r}"
        )
    return rig.with_(design_z0=z0_mm * 1e-3)


def add_plant_rig_option(p: argparse.ArgumentParser) -> None:
    """Register ``--plant-rig RIG.toml`` on ``p`` (read by :func:`plant_rig`)."""
    p.add_argument(
        "--plant-rig",
        metavar="RIG.toml",
        help="the true plant, when it differs from --rig (a model error): the controllers "
        "are still designed on --rig, with its gains, i0, volts per ampere and sensor "
        "calibration (default: the plant is --rig)",
    )


def plant_rig(args: argparse.Namespace, nominal: Any):
    """The true plant of ``args.plant_rig``, checked against ``nominal``; None without one.

    Raises
    ------
    MaglevError
        For a bad rig file, or a plant whose sampling period differs from the nominal's.
    """
    # lazy: CLI start-up time
    from maglevkit.experiments.catalog import load_rig

    if getattr(args, "plant_rig", None) is None:
        return None
    try:
        plant = load_rig(args.plant_rig)
        return plant.check_plant_of(nominal)
    except MaglevError as exc:
        raise MaglevError(f"--plant-rig: {exc}") from None


def add_spec_option(p: argparse.ArgumentParser) -> None:
    """Register the repeatable ``--spec NAME=VALUE`` on ``p`` (checked by :func:`specs`)."""
    p.add_argument(
        "--spec",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a design specification instead of its default, e.g. pd_settling_time=0.2 (s), "
        "omega_n=6 (rad/s) or tdc_fd_error_poles=-30,-30 (rad/s); repeatable. NAME is a field "
        "of maglevkit.control.design.Specs (docs/control.md)",
    )


def specs(args: argparse.Namespace):
    """The :class:`~maglevkit.control.design.Specs` of ``args.spec`` (the defaults if none).

    Raises
    ------
    MaglevError
        For a ``--spec`` without ``=``, an unknown name or a bad value (one line).
    """
    # lazy: CLI start-up time
    from maglevkit.control.specs import Specs

    pairs = []
    for text in args.spec:
        name, sep, value = text.partition("=")
        if not sep:
            raise MaglevError(f"--spec must be NAME=VALUE, e.g. omega_n=6; got {text!r}")
        pairs.append((name.strip(), value.strip()))
    return Specs.from_pairs(pairs)


@dataclass(frozen=True)
class RunOptions:
    """The checked common options: the nominal rig, a controller name, set-point mm,
    duration s, the design specifications (a :class:`~maglevkit.control.design.Specs`) and
    the true plant (``None``: the nominal rig is the plant)."""

    rig: Any
    controller: str
    setpoint_mm: float
    duration: float
    specs: Any
    memory_budget: float = BUDGET_MB
    plant: Any = None
    loaded: Any = None

    @property
    def designed_on(self) -> str:
        """Where the controller came from, for a one-line summary."""
        if self.loaded is not None:
            return f"the controller file {self.loaded.path}"
        return "--rig" if self.rig != _paper_rig() else "the paper rig"

    @property
    def plant_or_rig(self) -> Any:
        """The rig the run happens on: the true plant, or the nominal rig without one."""
        return self.rig if self.plant is None else self.plant

    @property
    def setpoint(self) -> float:
        """The set-point, m."""
        return self.setpoint_mm * 1e-3

    def build_controller(self):
        """The controller to run: the designed one of that name, or for ``c:DIR`` the export
        in DIR compiled on the host (:func:`maglevkit.export.load_c`), whose sample time must
        be the rig's. A designed controller comes from the design cache when the design is
        in it (without loading python-control), else from the design."""
        # lazy: CLI start-up time
        from maglevkit.control.designed import stored

        if self.loaded is not None:
            return self.loaded.controller.copy()
        if not self.controller.startswith(C_PREFIX):
            kept = stored(self.rig, None, self.specs)
            if kept is not None and self.controller in kept:
                return kept[self.controller]
            # lazy: python-control, only to compute a design the cache lacks (start-up time)
            from maglevkit.experiments.paper import controller_named

            return controller_named(self.rig, self.controller, self.specs)
        # lazy: CLI start-up time
        from maglevkit.export import load_c

        ctrl = load_c(self.controller[len(C_PREFIX) :])
        if abs(ctrl.sample_time - self.rig.sample_time) > 1e-12:
            raise MaglevError(
                f"--controller {self.controller} was exported for Ts = {ctrl.sample_time:g} s; "
                f"the rig samples at {self.rig.sample_time:g} s"
            )
        return ctrl

    @property
    def label(self) -> str:
        """How outputs name the controller: its report label, or ``C export of NAME``."""
        # lazy: CLI start-up time
        from maglevkit.experiments.catalog import LABELS

        return LABELS.get(self.controller, f"C export ({self.controller})")

    @property
    def stem(self) -> str:
        """The controller's part of output file names: ``pd``, ``c-DIR`` for an export,
        ``file-NAME`` for a controller file ``NAME.toml``."""
        if self.loaded is not None:
            return "file-" + self.loaded.path.stem
        if not self.controller.startswith(C_PREFIX):
            return self.controller
        return "c-" + Path(self.controller[len(C_PREFIX) :]).name


def _paper_rig():
    # lazy: CLI start-up time
    from maglevkit.plant import Rig  # lazy: keeps `maglev --help` free of Numba (startup)

    return Rig.paper()


def run_options(args: argparse.Namespace) -> RunOptions:
    """Check the options of :func:`add_run_options`; the set-point must lie within the stops.

    Exactly one of ``--controller`` and ``--controller-file`` names the controller; with a
    file, the nominal rig is the file's and ``--spec`` has nothing to design.
    """
    # lazy: CLI start-up time
    from maglevkit.experiments.catalog import CHOICES
    from maglevkit.validate import in_range, parse_number, positive

    loaded = None
    if args.controller_file is not None:
        if args.controller is not None:
            raise MaglevError("give --controller or --controller-file, not both")
        if args.spec:
            raise MaglevError(
                "--spec designs a controller; --controller-file brings one already designed "
                "(edit its [params] instead)"
            )
        loaded = controller_file(args.controller_file, args)
        rig, name = loaded.rig, loaded.controller.name
    else:
        if args.controller is None:
            raise MaglevError("--controller or --controller-file is required")
        name = args.controller
        if name not in CHOICES and not name.startswith(C_PREFIX):
            raise MaglevError(
                f"--controller must be one of {', '.join(CHOICES)} or c:DIR; "
                f"got {name!r}"
            )
        rig = rig_from_args(args)
    plant = plant_rig(args, rig)
    stops = (rig if plant is None else plant).stops
    lo_mm, top_mm = stops.z_min * 1e3, stops.z_max * 1e3
    setpoint = in_range(
        "--setpoint", parse_number("--setpoint", args.setpoint), lo_mm, top_mm, "mm"
    )
    duration = positive("--duration", parse_number("--duration", args.duration))
    budget = positive("--memory-budget", parse_number("--memory-budget", args.memory_budget))
    design_specs = loaded.specs if loaded is not None else specs(args)
    return RunOptions(rig, name, setpoint, duration, design_specs, budget, plant, loaded)


def output_path(option: str, text: str, kind: str) -> Path:
    """Check an output path before any work: ``kind`` is ``"file"`` or ``"dir"``.

    The path must not be a directory (for a file) or an existing file (for a directory),
    a directory must not be the current one or hold it (:func:`maglevkit.atomic.staged_dir`
    exchanges it), nothing on its way may be a file, and the nearest existing directory on
    its way must be writable. Missing directories are created when the results are written.

    Raises
    ------
    MaglevError
        One line naming ``option``, the path and what is wrong.
    """
    if not text:
        raise MaglevError(f"{option} must name a {'file' if kind == 'file' else 'directory'}")
    path = Path(text)
    try:
        if kind == "file" and path.is_dir():
            raise MaglevError(f"{option} {text}: is a directory; name a file")
        if kind == "dir" and path.exists() and not path.is_dir():
            raise MaglevError(f"{option} {text}: is a file, not a directory")
        here = Path.cwd().resolve()
        if kind == "dir" and (path.resolve() == here or path.resolve() in here.parents):
            raise MaglevError(
                f"{option} {text}: is the current directory or holds it; the results replace "
                "their folder at once, so name a folder of their own"
            )
        base = path.parent if kind == "file" else path
        while not base.exists() and base != base.parent:
            base = base.parent
        if not base.is_dir():
            raise MaglevError(f"{option} {text}: {base} is a file, so nothing can go under it")
        if not os.access(base, os.W_OK | os.X_OK):
            raise MaglevError(f"{option} {text}: cannot write in {base}")
    except (OSError, ValueError) as exc:
        if isinstance(exc, MaglevError):
            raise
        raise MaglevError(f"{option} {text!r}: not a usable path ({exc})") from None
    return path


def add_board_options(p: argparse.ArgumentParser, controller_default: str | None = None) -> None:
    """Register ``--controller`` (one designed controller, built into the firmware),
    ``--rig`` (the board's rig) and ``--spec`` for the firmware commands."""
    help_text = CONTROLLER_HELP.split("; or c:")[0]
    if controller_default is None:
        p.add_argument("--controller", required=True, help=help_text)
    else:
        p.add_argument(
            "--controller",
            default=controller_default,
            help=f"{help_text} (default {controller_default})",
        )
    p.add_argument(
        "--rig",
        metavar="RIG.toml",
        help="the board's rig (default firmware/rigs/paper-board.toml: the paper's "
        "rig with delay_samples = 1)",
    )
    add_spec_option(p)


def board_design(args: argparse.Namespace) -> tuple[Any, str, Any, Any]:
    """``(rig, rig path, specs, controller)`` of :func:`add_board_options`' options.

    Raises
    ------
    MaglevError
        For an unknown controller, or a bad rig file or specification (one line).
    """
    # lazy: CLI start-up time
    from maglevkit.experiments.catalog import CHOICES, load_rig
    from maglevkit.experiments.paper import controller_named
    from maglevkit.firmware.build import firmware_dir

    if args.controller not in CHOICES:
        raise MaglevError(
            f"--controller must be one of {', '.join(CHOICES)}; got {args.controller!r}"
        )
    path = args.rig or str(firmware_dir() / "rigs" / "paper-board.toml")
    rig = load_rig(path)
    design_specs = specs(args)
    return rig, path, design_specs, controller_named(rig, args.controller, design_specs)
