"""A virtual rig: the emulated ATmega328P firmware on the plant, behind a serial port.

:class:`VirtualRig` builds the firmware, runs it in simavr in lockstep with the plant
(:mod:`maglevkit.firmware.emulator`), paced to the wall clock, and bridges the board's
UART to a pseudo-terminal, so ``maglev run --driver serial:PATH`` drives it exactly as it
drives a board on ``/dev/ttyACM0``.

In host-loop mode the emulated clock waits for the host, as PIL's waits for the plant: after
the board sends the reading of sample k, the emulator runs no further than the start of
sample k + 1 until the host's command for it has arrived (or until ``host_wait`` s of wall
time have passed: then the board's own timeout acts, as with a host that died). So a slow
or loaded host machine sees the board's behaviour at its own period, not its own scheduling.
"""

from __future__ import annotations

import os
import time
import tty
from pathlib import Path
from typing import Any

from maglevkit.firmware.build import build
from maglevkit.firmware.emulator import F_CPU, Emulator, PlantBridge, aref_mv
from maglevkit.rt import protocol

#: Cycles before a tick where the emulator pauses for the host: 400 us at 16 MHz, after the
#: tick's reading is out (the tick and the 10-byte frame take about 400 us) and early
#: enough for the 15-byte command to come in (150 us at 1 Mbaud) before the next tick.
_LEAD = 6400


class VirtualRig:
    """The emulated board and the plant, behind a pseudo-terminal.

    Parameters
    ----------
    rig : maglevkit.plant.Rig
        The plant and the board's converters (``delay_samples = 1``).
    controller : maglevkit.control.base.Controller
        The controller the firmware is built with (for onboard mode).
    workdir : path-like
        The build folder.

    Attributes
    ----------
    port : str
        The pseudo-terminal's path, for ``--driver serial:PATH``.
    bridge : PlantBridge
        The plant (its ``io.z`` is the true position).
    """

    def __init__(self, rig: Any, controller: Any, workdir: str | Path, **build_args: Any) -> None:
        self._products = build(controller, rig, workdir, **build_args)
        self.bridge = PlantBridge(rig)
        self._master, slave = os.openpty()
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        self._slave = slave
        os.set_blocking(self._master, False)
        self._emu = Emulator(self._products.harness, self._products.avr_elf, aref_mv(rig))
        self._from_host, self._from_board = protocol.Reader(), protocol.Reader()
        self._waiting_for = -1  # the sample whose command the emulator waits for
        self._answered = -1

    def _host_bytes(self) -> bytes:
        try:
            data = os.read(self._master, 4096)
        except (BlockingIOError, OSError):
            return b""
        for msg in self._from_host.feed(data):
            if msg.name == "command":
                self._answered = max(self._answered, msg.fields["sample"])
        return data

    def serve(
        self, seconds: float | None = None, pace: float = 1.0, host_wait: float = 1.0
    ) -> None:
        """Run the board, ``pace`` emulated seconds per wall second at most, for ``seconds``
        of emulated time (None: until interrupted); in host-loop mode, wait up to
        ``host_wait`` s of wall time for each command (module docstring)."""
        until = self._emu.cycle
        t0, c0 = time.monotonic(), until
        end = None if seconds is None else until + int(seconds * F_CPU)
        out = bytearray()
        while end is None or until < end:
            data = self._host_bytes()
            deadline = time.monotonic() + host_wait
            while self._waiting_for > self._answered and time.monotonic() < deadline:
                time.sleep(50e-6)
                data += self._host_bytes()
            self._waiting_for = -1
            if data:
                self._emu.send_uart(data)
            period = self.bridge.period
            until += period
            if self.bridge.c0 is not None:  # stop just before a tick: its command is in
                ticks = -(-(until - self.bridge.c0 - _LEAD) // period)
                until = self.bridge.c0 + ticks * period - _LEAD
            for kind, cycle, value in self._emu.run(until, self.bridge.adc):
                if kind == "D":
                    self.bridge.dac(cycle, value)
                elif kind == "U":
                    out.append(value)
            for msg in self._from_board.feed(bytes(out)):
                if msg.name == "reading":
                    self._waiting_for = msg.fields["sample"]
            if out:
                try:
                    os.write(self._master, bytes(out))
                except BlockingIOError:
                    pass  # nobody reads the port: the board's bytes are lost, as on a wire
                out.clear()
            ahead = (until - c0) / F_CPU / pace - (time.monotonic() - t0)
            if ahead > 0:
                time.sleep(ahead)

    def close(self) -> None:
        """Stop the emulator and close the terminal."""
        self._emu.close()
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass

    def __enter__(self) -> VirtualRig:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
