"""The ATmega328P firmware in simavr, driven in lockstep from Python (``firmware/sim``).

:class:`Emulator` runs the harness ``maglev-sim`` as a subprocess and speaks its record
protocol (``firmware/sim/harness.c``): the harness stops the emulated clock at every A/D
sample and waits for the code, and reports every D/A latch, timing-pin edge and UART byte
with the cycle it happened at. :class:`PlantBridge` closes the loop with the plant:
:class:`~maglevkit.rt.io.SimulatedIO` on a clock that reads the emulator's cycle counter,
so the plant integrates exactly the emulated time between the converters' events.

The timing model: the plant is sampled at each period's start (the A/D's sampling edge,
on the timer's grid) and sees each D/A code from the cycle the D/A's output took it. With
the board's one-sample latch (``delay_samples = 1``) that is the next period's start, as
in the simulator; in its no-delay mode (``delay_samples = 0``) it is the sample instant
plus the tick's measured time (A/D read, controller, safety check, D/A load), where the
simulator applies the command at the instant. PIL keeps that time, as the board has it:
it is what the processor adds to SIL (docs/firmware.md gives its size).
"""

from __future__ import annotations

import math
import struct
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from maglevkit.errors import MaglevError
from maglevkit.firmware.period import F_CPU, board_period
from maglevkit.plant import kernels
from maglevkit.rt.io import SimulatedIO

__all__ = ["F_CPU", "Emulator", "EmulatorClock", "PlantBridge", "aref_mv"]

#: simavr runs its cycle timers between instructions, so a pin edge that the timer drives
#: in hardware is reported up to one instruction late (a few cycles); on silicon it is on
#: the timer's cycle. Events this close to a period boundary are put on it.
GRID_SLACK = 8

_U64 = struct.Struct("<Q")
_U16 = struct.Struct("<H")


class EmulatorClock:
    """A :class:`~maglevkit.rt.clock.Clock` on emulated time: s since the run's first
    sample. It never sleeps; the emulator moves it."""

    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        """Emulated time, s."""
        return self.t

    def sleep_until(self, t: float) -> None:
        """Never called by the lockstep (the emulator paces time)."""
        self.t = max(self.t, t)


class Emulator:
    """The harness process; use as a context manager.

    Parameters
    ----------
    harness : path-like
        The ``maglev-sim`` program.
    elf : path-like
        The ATmega328P image.
    aref_mv : int
        The voltage on the board's AREF pin, mV (:func:`aref_mv`): the on-chip A/D's
        reference when the rig's span is neither 5 V nor 1.1 V.
    """

    def __init__(self, harness: str | Path, elf: str | Path, aref_mv: int = 5000) -> None:
        self._proc = subprocess.Popen(
            [str(harness), str(elf), str(int(aref_mv))],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,  # simavr's own log; failures show as exit statuses
            bufsize=0,
        )
        self._out = self._proc.stdout
        self._in = self._proc.stdin
        self.cycle = 0

    def __enter__(self) -> Emulator:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        """Stop the harness (at once, if it does not quit)."""
        if self._proc.poll() is None:
            try:
                self._in.write(b"q")
                self._proc.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                self._proc.kill()
                self._proc.wait()

    def _read(self, n: int) -> bytes:
        """``n`` bytes from the harness (an unbuffered pipe may give fewer at a time)."""
        data = b""
        while len(data) < n:
            part = self._out.read(n - len(data))
            if not part:
                code = self._proc.poll()
                raise MaglevError(f"the emulator stopped (harness exit status {code})")
            data += part
        return data

    def send_uart(self, data: bytes) -> None:
        """Queue ``data`` for the board's UART input."""
        for k in range(0, len(data), 255):
            part = data[k : k + 255]
            self._in.write(b"u" + bytes([len(part)]) + part)

    def run(self, until: int, answer: Callable[[int], int]) -> Iterator[tuple[str, int, int]]:
        """Run to cycle ``until``; yield ``(kind, cycle, value)`` events in order.

        ``kind`` is ``"D"`` (value: the D/A code), ``"P"`` (the timing pin's level), ``"U"``
        (a UART byte) or ``"A"`` (an A/D sample, value 0): for each ``"A"``, ``answer(cycle)``
        gives the code the A/D returns, before the event is yielded.
        """
        self._in.write(b"r" + _U64.pack(int(until)))
        while True:
            kind = self._read(1)
            cycle = _U64.unpack(self._read(8))[0]
            self.cycle = cycle
            if kind == b"A":
                self._in.write(b"a" + _U16.pack(int(answer(cycle))))
                yield "A", cycle, 0
            elif kind == b"D":
                yield "D", cycle, _U16.unpack(self._read(2))[0]
            elif kind in (b"P", b"U"):
                yield kind.decode(), cycle, self._read(1)[0]
            elif kind == b"E":
                state = self._read(1)[0]
                if state not in (1, 2):  # simavr's cpu_Running, cpu_Sleeping
                    raise MaglevError(f"the emulated MCU stopped (simavr state {state})")
                return
            else:
                raise MaglevError(f"the emulator sent an unknown record {kind!r}")


def aref_mv(rig: Any) -> int:
    """The voltage on the board's AREF pin for ``rig``, mV: for the on-chip A/D (a 10-bit
    rig) its span's top (the MagnetoShield's 3.3 V), the reference it converts against;
    else the board's 5 V (the SPI A/D has its own)."""
    return round(float(rig.adc.v_max) * 1e3) if rig.adc.bits == 10 else 5000


class PlantBridge:
    """The plant behind the emulated converters: A/D codes out, D/A codes in.

    Parameters
    ----------
    rig : maglevkit.plant.Rig
        The plant and its converters (noise as in the rig file).
    seed : int
        The sensor noise seed.

    Attributes
    ----------
    io : SimulatedIO
        The plant (its ``z, v, i`` are the true state).
    samples : list of (float, float, int)
        ``(t s, true z m, A/D code)`` at each A/D sample. The board's timer samples every
        period, idle or not; the plant rests on its support, at 0 A, until a run drives it.
    period : int
        CPU cycles per sample (:func:`maglevkit.firmware.period.board_period` of the
        rig's ``sample_time``).
    """

    def __init__(self, rig: Any, seed: int = 0) -> None:
        self.clock = EmulatorClock()
        self.io = SimulatedIO(rig, self.clock, seed=seed)
        self._sp = rig.sensor_params()
        ap = rig.actuator_params()
        self._dac_lo = float(ap[kernels.AP.dac_lo])
        self._dac_step = (float(ap[kernels.AP.dac_hi]) - self._dac_lo) / float(
            ap[kernels.AP.dac_levels]
        )
        self.period = board_period(float(rig.sample_time)).cycles
        self.c0: int | None = None
        self.samples: list[tuple[float, float, int]] = []

    def _at(self, cycle: int) -> None:
        offset = cycle - self.c0
        k, phase = divmod(offset, self.period)
        if phase <= GRID_SLACK:
            offset = k * self.period
        elif phase >= self.period - GRID_SLACK:
            offset = (k + 1) * self.period
        self.clock.t = offset / F_CPU

    def adc(self, cycle: int) -> int:
        """The A/D code at ``cycle`` (the first call starts the plant's time)."""
        if self.c0 is None:
            self.c0 = cycle
        self._at(cycle)
        volts = self.io.read()
        code = int(kernels.adc_code(self._sp, volts)) if math.isfinite(volts) else 0
        self.samples.append((self.clock.t, self.io.z, code))
        return code

    def dac(self, cycle: int, code: int) -> None:
        """Apply a D/A code latched at ``cycle`` (ignored before the first sample)."""
        if self.c0 is None:
            return
        self._at(cycle)
        self.io.write(self._dac_lo + code * self._dac_step)
