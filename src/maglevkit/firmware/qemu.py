"""The STM32F4 firmware in ``qemu-system-arm -M netduinoplus2``, functionally, on the plant.

QEMU models the STM32F405's USARTs but neither its DAC nor its ADC's input, and it is not
cycle-accurate. So the QEMU build of the board (``firmware/stm32f4/board.c``,
``MAGLEV_QEMU``) carries the converters on USART1: the host sends each A/D code there and
gets the D/A code back, and it speaks the protocol on USART2 as with a real board. The
host (:func:`qemu_run`) is the period grid: it samples the plant, sends the code, applies
the answer at the next period's start (one sample of delay, as the board's timer does; in
the no-delay mode at the sample instant, QEMU having no cycle time to add) and integrates
the plant over one period. The result is checked against the SIL run of the
same export (fixed point for the paper's laws, as the AVR build), as PIL is; what it shows
is function (the core, the protocol, the arithmetic), never timing.
"""

from __future__ import annotations

import socket
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from maglevkit.errors import MaglevError
from maglevkit.export import load_c
from maglevkit.firmware.agreement import sil_bound
from maglevkit.firmware.build import build, default_precision
from maglevkit.firmware.emulator import PlantBridge
from maglevkit.firmware.pil import PilResult, answers_as
from maglevkit.rt import protocol
from maglevkit.sim import Scenario, simulate
from maglevkit.sim.scenario import sample_index

#: Seconds to wait for QEMU's sockets, and for any one answer of the board.
_TIMEOUT_S = 10.0


def _connect(path: Path) -> socket.socket:
    deadline = time.monotonic() + _TIMEOUT_S
    while True:
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            sock.connect(str(path))
        except OSError:
            sock.close()
            if time.monotonic() > deadline:
                raise MaglevError("qemu-system-arm did not open its serial sockets") from None
            time.sleep(0.05)
            continue
        sock.settimeout(_TIMEOUT_S)
        return sock


class QemuBoard:
    """``qemu-system-arm`` running the QEMU build of the STM32F4 image; a context manager.

    Parameters
    ----------
    elf : path-like
        The image (``Build.stm32_qemu_elf``).
    """

    def __init__(self, elf: str | Path) -> None:
        self._dir = tempfile.TemporaryDirectory(prefix="maglev-qemu-")
        d = Path(self._dir.name)
        chardevs = []
        for name in ("conv", "link"):
            chardevs += ["-chardev", f"socket,id={name},path={d / name},server=on,wait=off"]
        self._proc = subprocess.Popen(
            [
                "qemu-system-arm",
                "-M",
                "netduinoplus2",
                "-kernel",
                str(elf),
                "-display",
                "none",
                "-monitor",
                "none",
                *chardevs,
                "-serial",
                "chardev:conv",
                "-serial",
                "chardev:link",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            self.conv, self.link = _connect(d / "conv"), _connect(d / "link")
        except MaglevError:
            self.close()
            raise
        self.reader = protocol.Reader()

    def __enter__(self) -> QemuBoard:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        """Stop QEMU and remove its sockets."""
        if self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
        self._dir.cleanup()

    def exchange(self, code: int) -> int:
        """One tick: the A/D code in, the board's D/A code out."""
        self.conv.sendall(int(code).to_bytes(2, "little"))
        data = b""
        while len(data) < 2:
            part = self.conv.recv(2 - len(data))
            if not part:
                raise MaglevError("the QEMU board closed its converter port")
            data += part
        return int.from_bytes(data, "little")

    def hello(self) -> list[protocol.Message]:
        """Say hello until the board answers (QEMU drops what arrives before the firmware
        turns its USART on); return the frames received."""
        deadline = time.monotonic() + _TIMEOUT_S
        while time.monotonic() < deadline:
            self.link.sendall(protocol.encode("hello", 0))
            msgs = self.messages(wait=0.05)
            if any(m.name == "hello_reply" for m in msgs):
                return msgs
        raise MaglevError("the QEMU board never answered hello")

    def messages_until(self, done: Any) -> list[protocol.Message]:
        """The frames the board sends until one satisfies ``done(message)`` (or
        :data:`_TIMEOUT_S` has passed: QEMU's guest runs as the host machine lets it)."""
        deadline, msgs = time.monotonic() + _TIMEOUT_S, []
        while time.monotonic() < deadline:
            msgs += self.messages(wait=0.02)
            if any(done(m) for m in msgs):
                break
        return msgs

    def messages(self, wait: float = 0.0) -> list[protocol.Message]:
        """The frames the board has sent on its link so far (after ``wait`` s)."""
        time.sleep(wait)
        self.link.setblocking(False)
        try:
            data = b""
            while True:
                try:
                    part = self.link.recv(4096)
                except BlockingIOError:
                    break
                if not part:
                    break
                data += part
        finally:
            self.link.settimeout(_TIMEOUT_S)
        return self.reader.feed(data)


def qemu_run(
    rig: Any,
    controller: Any,
    *,
    duration: float = 1.0,
    setpoint: float = 1.5e-3,
    workdir: str | Path | None = None,
) -> PilResult:
    """Run ``controller`` on the QEMU STM32F4 against the plant, and against SIL.

    The arguments are :func:`maglevkit.firmware.pil.pil`'s. The result's ``cycles`` are the
    board's SysTick counts of each tick in QEMU's virtual time, which is not cycle-accurate:
    they show that the count runs, not how long a tick takes on silicon.
    """
    if duration <= rig.control_start:
        raise MaglevError(
            f"--duration must exceed the rig's control start {rig.control_start:g} s; "
            f"got {duration:g} s"
        )
    with tempfile.TemporaryDirectory(prefix="maglev-qemu-build-") as tmp:
        root = Path(workdir) if workdir is not None else Path(tmp)
        products = build(controller, rig, root, ("stm32-qemu",))
        ts = float(rig.sample_time)
        n = sample_index(duration, ts) + 1
        bridge = PlantBridge(rig)
        with QemuBoard(products.stm32_qemu_elf) as board:
            msgs = board.hello()
            board.link.sendall(
                protocol.encode(
                    "configure",
                    1,
                    mode=0,
                    control_start=sample_index(float(rig.control_start), ts),
                    n_samples=n,
                    setpoint=setpoint,
                )
                + protocol.encode("start", 2)
            )
            msgs += board.messages(wait=0.2)
            period, late = bridge.period, int(rig.delay_samples)
            for k in range(n + 1):  # the last tick only stops the run
                code = bridge.adc(k * period)
                bridge.dac((k + late) * period, board.exchange(code))
                msgs += board.messages()  # drained each tick: QEMU stalls the guest otherwise
            msgs += board.messages_until(
                lambda m: m.name == "telemetry" and m.fields["stop_reason"] != 0
            )
            board.link.sendall(protocol.encode("stats_request", 3))
            msgs += board.messages_until(lambda m: m.name == "stats")
        sil = simulate(rig, load_c(products.gen), Scenario(duration=duration, setpoint=setpoint))
    hello = next((m for m in msgs if m.name == "hello_reply"), None)
    if not answers_as(hello, controller.name):
        raise MaglevError("the QEMU board did not answer hello with this controller")
    tel = [m.fields for m in msgs if m.name == "telemetry"]
    stats = next((m.fields for m in msgs if m.name == "stats"), {})
    stop = next((t["stop_reason"] for t in tel if t["stop_reason"] != 0), None)
    u_pil = np.full(n, np.nan)
    for t in tel:
        if t["sample"] < n:
            u_pil[t["sample"]] = t["command"]
    z_pil = np.array([s[1] for s in bridge.samples[:n]])
    return PilResult(
        controller=controller.name,
        precision=default_precision(controller),
        max_abs_dz_m=float(np.max(np.abs(z_pil - sil.z[0, :n]))),
        bound_m=sil_bound(rig, controller, setpoint),
        cycles=np.array([stats.get("cycles_max", 0)]),
        overruns=int(stats.get("overruns", 0)),
        stop_reason=protocol.FIRMWARE_STOPS.get(stop, str(stop)),
        dropped={f"host_{k}": v for k, v in board.reader.counts.items()},
        z_pil=z_pil,
        z_sil=sil.z[0, :n],
        u_pil=u_pil,
        u_sil=sil.u[0, :n],
    )
