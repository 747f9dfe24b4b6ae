"""The fixed-rate control loop: read, check, compute, check, write, on absolute deadlines.

Sample k is due at ``t0 + k Ts`` (``Ts = rig.sample_time``, ``t0`` the loop's start on its
clock). The loop waits for the deadline, reads the sensor, converts the volts to an A/D
code (for the safety check) and to a position (for the controller), updates the
controller (0 A before ``rig.control_start``), passes the reading and the command through
the safety check (:func:`maglevkit.rt.safety.check`) and writes what the check returns:
the command clamped to the coil's peak rating, or 0 A on a trip. *Lateness* is how long
after its deadline a sample was read, s: the loop's jitter. A sample read a whole period
or more late means deadlines were *missed*: the loop skips to the next deadline still
ahead (the grid stays fixed) and counts the skipped ones, unless the gap since the last
good sample is already over the limit, when it reads at once and the check trips.
The log keeps, per sample, when it was read and when its command was written (relative to
its deadline), and the controller's law and parameters: all that ``maglev replay`` needs to
run the same scenario on the model (:mod:`maglevkit.experiments.replay`).

Whatever ends the run (the duration, a trip of the check, a driver's error, a signal, an
exception of the controller) it ends the same way: 0 A written at once, ``close()``
called exactly once, and the log kept up to and including the last sample, with the
stop reason and the first error. SIGINT and SIGTERM are deferred during the loop
(:func:`maglevkit.signals.deferred`): the loop sees them before the next read.
"""

from __future__ import annotations

import gc
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from maglevkit import signals
from maglevkit.control.params_text import params_text
from maglevkit.csvfile import cell as csv_cell
from maglevkit.csvfile import read_csv, write_csv
from maglevkit.errors import MaglevError
from maglevkit.rt import safety
from maglevkit.rt.clock import Clock, PerfClock
from maglevkit.rt.io import Chain, Driver
from maglevkit.sim.scenario import sample_index
from maglevkit.validate import finite, positive

#: Why a run ended: every name of :data:`maglevkit.rt.safety.REASONS` but ``ok``.
STOP_REASONS = tuple(name for name in safety.REASONS if name != "ok")

#: The columns of a log, in order, each with its CSV header name and unit.
COLUMNS = {
    "time": ("t", "s"),
    "raw": ("raw", "V"),
    "reading": ("reading", "mm"),
    "reference": ("reference", "mm"),
    "command": ("command", "A"),
    "lateness": ("lateness", "us"),
    "written": ("written", "us"),
}

#: Columns a log written before they existed may lack (read as NaN).
OPTIONAL_COLUMNS = ("written",)

#: Bytes per sample the loop allocates for its log (one float per column).
LOG_BYTES_PER_SAMPLE = 8 * len(COLUMNS)

#: The scalars a saved log keeps in its ``# key: value`` lines, with their CSV keys (SI).
_META = {
    "missed": "missed",
    "worst_lateness": "worst_lateness_s",
    "stop_reason": "stop_reason",
    "error": "error",
    "sample_time": "sample_time_s",
    "control_start": "control_start_s",
    "controller": "controller",
    "controller_law": "controller_law",
    "controller_params": "controller_params",
}

#: ``# key`` lines a log written before they existed may lack (read as ``""``).
_OPTIONAL_META = ("controller", "controller_law", "controller_params")


class Sample(NamedTuple):
    """One sample as :func:`run` passes it to ``on_sample``.

    Attributes
    ----------
    index : int
        k, the sample's place on the grid ``t0 + k Ts``.
    time : float
        ``k Ts``, s since the start.
    raw : float
        The driver's reading, V (NaN if it was not a number).
    reading : float
        Measured position, m (NaN if the raw reading was not a finite number).
    reference : float
        Set-point command, m.
    command : float
        Coil-current command written, A.
    lateness : float
        How late the sample was read, s.
    written : float
        How late its command was handed to the driver's ``write``, s.
    """

    index: int
    time: float
    raw: float
    reading: float
    reference: float
    command: float
    lateness: float
    written: float


@dataclass(frozen=True)
class RunLog:
    """What a run recorded: one row per executed sample, the tripping sample included.

    Attributes
    ----------
    time : ndarray (T,)
        Nominal sample times ``k Ts``, s since the start (skipped samples are absent).
    raw : ndarray (T,)
        The driver's reading, V (NaN where it was not a number, or where ``read`` raised).
    reading : ndarray (T,)
        Measured position, m (NaN where the raw reading was not a finite number).
    reference : ndarray (T,)
        Set-point command, m.
    command : ndarray (T,)
        Coil-current command written at the sample, A: the safety check's output (0 before
        the control start and at a trip, else the controller's command clamped to the
        coil's peak rating).
    lateness : ndarray (T,)
        Read time minus deadline, s.
    written : ndarray (T,)
        When the command was handed to the driver's ``write``, minus the deadline, s (NaN
        where the read raised, or in a log that predates this column).
    missed : int
        Deadlines skipped because the loop was a period or more late.
    worst_lateness : float
        The largest lateness of any wake-up, s, skipped deadlines included (the lateness
        of an executed sample is below Ts by construction; this one is not).
    stop_reason : str
        One of :data:`STOP_REASONS`.
    error : str
        The first error, ``"Type: message"`` (later ones follow after ``"; then "``), or
        ``""``.
    sample_time : float
        Ts, s.
    control_start : float
        When control started, s.
    controller : str
        The controller's name (``"pd"``, ``"tdc-obs-rate"``, ...), or ``""``.
    controller_law : str
        Its law, a key of :data:`maglevkit.control.laws.LAWS`, or ``""`` (a C export).
    controller_params : str
        Its parameters, :func:`maglevkit.control.params_text.params_text`, or ``""``.
    """

    time: np.ndarray
    raw: np.ndarray
    reading: np.ndarray
    reference: np.ndarray
    command: np.ndarray
    lateness: np.ndarray
    written: np.ndarray
    missed: int
    worst_lateness: float
    stop_reason: str
    error: str
    sample_time: float
    control_start: float
    controller: str = ""
    controller_law: str = ""
    controller_params: str = ""

    @property
    def jitter_median(self) -> float:
        """Median lateness, s (NaN without samples)."""
        return float(np.median(self.lateness)) if self.lateness.size else math.nan

    @property
    def jitter_max(self) -> float:
        """Largest lateness, s (NaN without samples)."""
        return float(self.lateness.max()) if self.lateness.size else math.nan

    def save(self, path: str | os.PathLike) -> Path:
        """Write the log as CSV (:mod:`maglevkit.csvfile`), whole or not at all.

        ``# key: value`` lines for ``missed``, ``worst_lateness_s``, ``stop_reason``,
        ``error``, ``sample_time_s``, ``control_start_s``, ``controller``,
        ``controller_law`` and ``controller_params``, then the header
        ``t_s,raw_V,reading_mm,reference_mm,command_A,lateness_us,written_us``
        (:data:`COLUMNS`) and one row per sample (``nan`` where a value is NaN).
        """
        columns = {cell: (getattr(self, name), unit) for name, (cell, unit) in COLUMNS.items()}
        meta = {key: " ".join(str(getattr(self, name)).split()) for name, key in _META.items()}
        return write_csv(path, columns, meta)

    @classmethod
    def load(cls, path: str | os.PathLike) -> RunLog:
        """Read a log written by :meth:`save` (or by an earlier version, without the
        :data:`OPTIONAL_COLUMNS` and the controller's lines)."""
        want = ",".join(csv_cell(cell, unit) for cell, unit in COLUMNS.values())
        try:
            table = read_csv(path)
            meta = table.meta
            size = len(table.columns[COLUMNS["time"][0]])
            columns = [
                np.full(size, np.nan)
                if name in OPTIONAL_COLUMNS and cell not in table.columns
                else np.ascontiguousarray(table.columns[cell])
                for name, (cell, _) in COLUMNS.items()
            ]
            return cls(
                *columns,
                missed=int(meta[_META["missed"]]),
                worst_lateness=float(meta[_META["worst_lateness"]]),
                stop_reason=meta[_META["stop_reason"]],
                error=meta[_META["error"]],
                sample_time=float(meta[_META["sample_time"]]),
                control_start=float(meta[_META["control_start"]]),
                **{name: meta.get(_META[name], "") for name in _OPTIONAL_META},
            )
        except (MaglevError, KeyError, ValueError) as exc:
            raise MaglevError(
                f"{path} is not a maglev run log (a {want} table with its # lines): {exc}"
            ) from None


def run(
    controller: Any,
    io: Driver,
    rig: Any,
    reference: float | Callable[[float], float],
    duration: float,
    *,
    clock: Clock | None = None,
    on_sample: Callable[[Sample], Any] | None = None,
    limits: safety.Limits | None = None,
) -> RunLog:
    """Run ``controller`` on the rig behind ``io`` in real time for ``duration`` s.

    Parameters
    ----------
    controller : maglevkit.control.base.Controller
        One run's parameters. It is not modified: the loop runs a copy, reset with the
        first reading.
    io : Driver
        The rig's channels (:mod:`maglevkit.rt.io`). Once the arguments are checked, the
        loop owns it: it ends with the volts of 0 A written and ``io.close()`` called
        once, whatever happens.
    rig : maglevkit.plant.Rig
        Sample time, control start, and the conversions (:class:`~maglevkit.rt.io.Chain`).
    reference : float or callable
        The set-point command, m: a constant, or a function of the time since the start
        (s) evaluated at each sample's nominal time.
    duration : float
        Run length, s: samples ``0 .. duration / Ts`` (as the simulator).
    clock : Clock, optional
        Default: a new :class:`~maglevkit.rt.clock.PerfClock`. A
        :class:`~maglevkit.rt.clock.FakeClock` runs without sleeping.
    on_sample : callable, optional
        Called with a :class:`Sample` after each write; an exception it raises stops the
        run (``software_error``).
    limits : maglevkit.rt.safety.Limits, optional
        The safety limits; default ``safety.limits(rig)``.

    Returns
    -------
    RunLog
        Never raises once the arguments are checked: every stop is a ``stop_reason``, and
        an error is kept in ``error``.
    """
    duration = positive("duration", duration)
    limits = safety.limits(rig) if limits is None else limits
    if not isinstance(limits, safety.Limits):
        raise MaglevError(f"limits must be a maglevkit.rt.safety.Limits; got {limits!r}")
    ref = reference if callable(reference) else _constant(finite("reference", reference))
    clock = PerfClock() if clock is None else clock
    chain = Chain(rig)
    ts = float(rig.sample_time)
    n_t = sample_index(duration, ts) + 1
    k_start = sample_index(float(rig.control_start), ts)

    rows = np.full((len(COLUMNS), n_t), np.nan)
    count = missed = k = 0
    u_last = 0.0  # the last command written: the calibration's feedthrough compensation
    worst = 0.0
    reason, errors = "completed", []
    state = safety.initial_state()
    t_good: float | None = None
    collecting = gc.isenabled()
    with signals.deferred() as flag:
        gc.disable()  # a collection pass can take longer than a sample period
        stage = "software"
        try:
            ctrl = controller.copy()
            _warm_up(ctrl.copy(), chain, limits)  # an error here is a stop like any other
            t0 = clock.now()
            while k < n_t:
                deadline = t0 + k * ts
                clock.sleep_until(deadline)
                if flag.signum is not None:
                    reason = flag.reason
                    break
                late = clock.now() - deadline
                worst = max(worst, late)
                if late >= ts and (t_good is None or clock.now() - t_good <= limits.max_gap):
                    skipped = min(int(late // ts), n_t - k)  # none past the end
                    missed += skipped
                    k += skipped
                    continue
                stage = "software"
                t, r = k * ts, float(ref(k * ts))
                stage = "read"
                raw = _number(io.read())
                t_read = clock.now()
                stage = "software"
                elapsed = ts if t_good is None else t_read - t_good
                code = safety.reading_code(chain.sp, raw)
                y = chain.position(raw, u_last) if math.isfinite(raw) else math.nan
                if count == 0:
                    ctrl.reset(1, y)
                u = float(ctrl.update(y, r)[0]) if k >= k_start else 0.0
                state, trip, u = safety.check(limits, state, code, u, elapsed)
                rows[:, count] = (t, raw, y, r, u, late, math.nan)
                count += 1
                if trip:
                    reason = safety.NAMES[trip]
                stage = "write"
                rows[-1, count - 1] = written = clock.now() - deadline
                io.write(chain.volts(u))
                u_last = u
                stage = "software"
                if trip:
                    break
                t_good = t_read
                if on_sample is not None:
                    on_sample(Sample(k, t, raw, y, r, u, late, written))
                k += 1
        except Exception as exc:
            if reason == "completed":
                reason = (
                    exc.reason
                    if isinstance(exc, safety.SafetyStop)
                    else {"read": "read_error", "write": "write_error"}.get(stage, "software_error")
                )
            errors.append(f"{type(exc).__name__}: {exc}")
            if stage == "read":  # the tripping sample: no reading, 0 A written below
                rows[:, count] = (t, math.nan, math.nan, r, 0.0, late, math.nan)
                count += 1
        finally:
            reason = _stop(io, chain, reason, errors)
            if collecting:
                gc.enable()
    return RunLog(
        *(col[:count].copy() for col in rows),
        missed=missed,
        worst_lateness=worst,
        stop_reason=reason,
        error="; then ".join(errors),
        sample_time=ts,
        control_start=float(rig.control_start),
        **_described(controller),
    )


def _described(controller: Any) -> dict[str, str]:
    """The log's ``controller``, ``controller_law`` and ``controller_params`` lines (only
    the name, or nothing, for an object that is not a single-run controller of a law)."""
    name = str(getattr(controller, "name", ""))
    law = getattr(type(controller), "law", None)
    if law is None or getattr(controller, "batch_size", 0) != 1:
        return {"controller": name}
    return {"controller": name, "controller_law": law.name,
            "controller_params": params_text(controller)}


def _stop(io: Driver, chain: Chain, reason: str, errors: list[str]) -> str:
    """Write 0 A, then close the driver once; return the stop reason, which a failure here
    sets only if nothing else stopped the run first (the first error is the one kept)."""
    for what, action in (
        ("write_error", lambda: io.write(chain.volts(0.0))),
        ("close_error", io.close),
    ):
        try:
            action()
        except Exception as exc:
            errors.append(f"{type(exc).__name__}: {exc}")
            if reason == "completed":
                reason = what
    return reason


def _number(raw: Any) -> float:
    """A driver's reading as a float: NaN when it is not a number."""
    try:
        return float(raw)
    except (TypeError, ValueError, OverflowError):
        return math.nan


def _constant(value: float) -> Callable[[float], float]:
    """The reference function of a constant set-point ``value`` m."""
    return lambda t: value


def _warm_up(ctrl: Any, chain: Chain, limits: safety.Limits) -> None:
    """Compile the controller's kernel, the chain and the code conversion before the first
    deadline, and run the check once."""
    y = chain.position(0.0)
    ctrl.reset(1, y)
    u = float(ctrl.update(y, y)[0])
    code = safety.reading_code(chain.sp, 0.0)
    safety.check(limits, safety.initial_state(), code, u, limits.sample_time)
    chain.volts(0.0)
