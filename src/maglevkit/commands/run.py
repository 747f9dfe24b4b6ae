"""``maglev run``: run a designed controller in real time on a rig behind an I/O driver.

``--driver sim`` (the default) puts the simulated rig behind the driver protocol, so the
loop, its timing and its safety stop can be tried on any machine; ``--driver
fault:KIND@S[,...]`` adds injected faults to it (:mod:`maglevkit.rt.faults`). A hardware
driver is a class implementing :class:`maglevkit.rt.io.Driver` (``read`` V,
``write(volts)``, ``close``), constructed with the rig, named ``module:Class``
(``docs/realtime.md``). With ``--driver sim`` (or ``fault:``), ``--plant-rig`` makes the
simulated rig a different plant from ``--rig``: the loop still converts volts, and the
safety limits are still derived, with ``--rig``, the model the software knows.

Every option, the rig, the controller's design, the ``--out`` path and the memory the log
needs are checked, and the driver is constructed, before the first write; a mistake is
one line on stderr and exit status 2, with nothing energized. The exit status then names
how the run ended (:mod:`maglevkit.exits`): 0 completed, 3 a safety stop, 130 SIGINT,
143 SIGTERM.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
from collections.abc import Callable
from typing import Any

from maglevkit import exits, memory, signals
from maglevkit.commands.options import add_run_options, output_path, run_options
from maglevkit.errors import MaglevError

_HELP_DRIVER = (
    "sim (the simulated rig, in real time; default); serial:PORT, a board running the "
    "project's firmware, or the port of maglev virtual-rig (see --mode); "
    "fault:KIND@S[,KIND@S...], the simulated "
    "rig with faults injected from S s on (KIND: nan, inf, text, adc-low, adc-high, "
    "sensor-low, sensor-high, freeze, spike=MM, stall=S, read-error, write-error, "
    "close-error; docs/realtime.md); or module:Class, a class implementing the "
    "maglevkit.rt.io.Driver protocol (read() -> sensor volts at the A/D input, write(volts) "
    "to the D/A, close()), constructed as Class(rig)"
)

_CLASS = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")

#: The prefix of ``--driver fault:...``.
FAULT_PREFIX = "fault:"

#: The prefix of ``--driver serial:PORT``.
SERIAL_PREFIX = "serial:"


def add_parser(subparsers) -> None:
    """Register ``maglev run``."""
    p = subparsers.add_parser(
        "run",
        help="run a controller in real time on a rig behind an I/O driver",
        description="Run a designed controller at the rig's sample time on absolute deadlines; "
        "print the timing statistics, the stop reason and the final position. The command is "
        "0 A before the control start; every sample passes the safety check "
        "(docs/realtime.md): commands are clamped to the coil's peak rating, and the run "
        "stops at 0 A on a bad, railed, frozen or out-of-span reading, the magnet stuck at a "
        "stop, the coil's I2t budget spent, an overrun, a driver error, SIGINT or SIGTERM.",
        epilog=exits.HELP,
    )
    add_run_options(p, default_duration="5")
    p.add_argument("--driver", default="sim", metavar="DRIVER", help=_HELP_DRIVER)
    p.add_argument(
        "--mode",
        default="host",
        choices=("host", "onboard"),
        help="with --driver serial:PORT: host (the board does I/O, this loop computes; "
        "default) or onboard (the board runs the controller it was built with; this side "
        "configures the run and logs its telemetry)",
    )
    p.add_argument(
        "--window",
        metavar="LO:HI",
        help="calibrated readings allowed, mm, e.g. -1:5 (default: no window beyond the "
        "readings the rig can produce)",
    )
    p.add_argument(
        "--max-late",
        default="10",
        metavar="N",
        help="stop when the gap between good samples exceeds 1 + N periods (default 10)",
    )
    p.add_argument(
        "--stop-time",
        default="1.5",
        metavar="S",
        help="stop when the magnet stays at the support or the coil face for S s with a "
        "command that holds it there (default 1.5)",
    )
    p.add_argument(
        "--frozen-time",
        default="0.05",
        metavar="S",
        help="stop when one A/D code repeats for S s, on a rig noisy enough (default 0.05)",
    )
    p.add_argument("--out", metavar="FILE", help="write the run log (CSV) to FILE")
    p.set_defaults(func=run)


def parse_window(text: str | None) -> tuple[float, float] | None:
    """``"LO:HI"`` in mm -> ``(lo, hi)`` in m (None stays None)."""
    # lazy: CLI start-up time (NumPy)
    from maglevkit.validate import finite, parse_number

    if text is None:
        return None
    lo, sep, hi = text.partition(":")
    if not sep:
        raise MaglevError(f"--window must be LO:HI in mm, e.g. -1:5; got {text!r}")
    lo_mm = finite("--window LO", parse_number("--window LO", lo))
    hi_mm = finite("--window HI", parse_number("--window HI", hi))
    if not lo_mm < hi_mm:
        raise MaglevError(f"--window must have LO < HI; got {text!r}")
    return lo_mm * 1e-3, hi_mm * 1e-3


def load_driver(spec: str) -> type:
    """The driver class named ``module:Class``; it must have ``read``, ``write``, ``close``."""
    if not _CLASS.match(spec):
        raise MaglevError(f"--driver must be sim, fault:KIND@S or module:Class; got {spec!r}")
    module_name, _, class_name = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:
        raise MaglevError(
            f"--driver {spec}: cannot import {module_name!r}: {type(exc).__name__}: {exc}"
        ) from None
    cls = getattr(module, class_name, None)
    missing = [m for m in ("read", "write", "close") if not callable(getattr(cls, m, None))]
    if cls is None or missing:
        raise MaglevError(
            f"--driver {spec}: not a driver class (needs read, write and close methods)"
        )
    return cls


def safety_options(args: argparse.Namespace):
    """The :class:`~maglevkit.rt.safety.SafetyOptions` of the command line."""
    # lazy: CLI start-up time
    from maglevkit.rt.safety import SafetyOptions
    from maglevkit.validate import parse_number, positive

    def number(option: str) -> float:
        return positive(option, parse_number(option, getattr(args, option[2:].replace("-", "_"))))

    return SafetyOptions(
        max_late=number("--max-late"),
        stop_time=number("--stop-time"),
        frozen_time=number("--frozen-time"),
        window=parse_window(args.window),
    )


def serial_port(spec: str) -> str:
    """The port of ``serial:PORT``."""
    port = spec[len(SERIAL_PREFIX) :]
    if not port:
        raise MaglevError("--driver serial:PORT needs a port, e.g. serial:/dev/ttyACM0")
    return port


def driver_factory(spec: str) -> Callable[[Any, Any], Any]:
    """Check ``--driver`` now; return ``make(rig, clock)``, which constructs the driver
    (a constructor's error is a user's mistake: nothing was energized)."""
    # lazy: CLI start-up time
    from maglevkit.rt import FaultyIO, SimulatedIO, parse_faults

    if spec == "sim":
        return SimulatedIO
    if spec.startswith(SERIAL_PREFIX):
        # lazy: CLI start-up time
        from maglevkit.rt.serial import SerialIO

        port = serial_port(spec)
        return lambda rig, clock: SerialIO(rig, port)
    if spec.startswith(FAULT_PREFIX):
        faults = parse_faults(spec[len(FAULT_PREFIX) :])
        return lambda rig, clock: FaultyIO(SimulatedIO(rig, clock), rig, clock, faults)
    cls = load_driver(spec)

    def make(rig: Any, clock: Any) -> Any:
        try:
            return cls(rig)
        except Exception as exc:
            raise MaglevError(
                f"--driver {spec}: the driver could not be constructed: {type(exc).__name__}: {exc}"
            ) from None

    return make


def run(args: argparse.Namespace) -> int:
    """Check everything, build the controller and the driver, run, print, keep the log."""
    # lazy: CLI start-up time
    from maglevkit.rt import PerfClock, safety
    from maglevkit.rt import run as run_loop
    from maglevkit.rt.loop import LOG_BYTES_PER_SAMPLE
    from maglevkit.rt.safety import MEANINGS

    opts = run_options(args)
    rig, setpoint, duration = opts.rig, opts.setpoint_mm, opts.duration
    simulated = args.driver == "sim" or args.driver.startswith(FAULT_PREFIX)
    if not simulated and opts.plant is not None:
        raise MaglevError("--plant-rig needs --driver sim: a hardware driver's plant is the rig")
    if duration <= rig.control_start:
        raise MaglevError(
            f"--duration must exceed the rig's control start {rig.control_start:g} s; "
            f"got {duration:g} s"
        )
    make_driver = driver_factory(args.driver)
    limits = safety.limits(rig, safety_options(args))
    out = output_path("--out", args.out, "file") if args.out else None
    memory.require(
        f"a {duration:g} s run's log",
        LOG_BYTES_PER_SAMPLE * (duration / rig.sample_time + 1),
        opts.memory_budget,
        "shorten --duration or raise --memory-budget MB",
    )
    if args.mode == "onboard" and not args.driver.startswith(SERIAL_PREFIX):
        raise MaglevError("--mode onboard needs --driver serial:PORT (a board runs the controller)")
    onboard = args.mode == "onboard" and args.driver.startswith(SERIAL_PREFIX)
    controller = None if onboard else opts.build_controller()
    started = (
        f"maglev run: running {opts.label} to {setpoint:g} mm for {duration:g} s on "
        f"{args.driver}; Ctrl-C or SIGTERM stops it at 0 A"
    )

    def announce(sample: Any) -> None:
        if sample.index == 0:
            print(started, file=sys.stderr, flush=True)

    start = rig.control_start
    # From the driver's construction on, a signal only sets the flag: the loop sees it at
    # its first sample and ends the run as any stop (0 A, one close, the log).
    with signals.deferred() as flag:
        if onboard:
            # lazy: CLI start-up time
            from maglevkit.rt.serial import Link, prepare_onboard, run_onboard

            io = Link(serial_port(args.driver))
            try:
                prepare_onboard(io, rig, opts.controller, setpoint * 1e-3, duration)
            except MaglevError:
                io.close()
                raise
            print(started, file=sys.stderr, flush=True)
            log = run_onboard(io, rig, setpoint * 1e-3, flag)
        else:
            clock = PerfClock()
            io = make_driver(opts.plant_or_rig if simulated else rig, clock)
            clock = getattr(io, "clock", clock)  # a board that paces the loop with its timer
            log = run_loop(
                controller,
                io,
                rig,
                lambda t: setpoint * 1e-3 if t >= start else 0.0,
                duration,
                clock=clock,
                on_sample=announce,
                limits=limits,
            )
        _summary(log, setpoint, io if simulated else None)
        print(
            f"stop: {log.stop_reason}: {MEANINGS[log.stop_reason]}"
            + (f" ({log.error})" if log.error else ""),
            file=sys.stdout if log.stop_reason == "completed" else sys.stderr,
        )
        if out is not None:
            print(f"wrote {log.save(out)}")
    status = exits.for_reason(log.stop_reason)
    if status == exits.OK and flag.signum is not None:  # a signal while the log was written
        status = exits.for_reason(flag.reason)
    return status


def _summary(log: Any, setpoint: float, simulated: Any) -> None:
    """Print the timing, the stop time and the final position."""
    ts_us = log.sample_time * 1e6
    print(f"samples: {log.time.size} at Ts = {ts_us:g} us, missed deadlines: {log.missed}")
    print(
        f"lateness: median {log.jitter_median * 1e6:.1f} us, max {log.jitter_max * 1e6:.1f} us, "
        f"worst wake-up {log.worst_lateness * 1e6:.1f} us"
    )
    if log.time.size:
        print(f"stopped at {log.time[-1]:.3f} s; then 0 A written and the driver closed")
        print(f"final reading: {log.reading[-1] * 1e3:.4f} mm (set-point {setpoint:g} mm)")
    if simulated is not None:
        print(f"final true position (simulated rig): {simulated.z * 1e3:.4f} mm")
