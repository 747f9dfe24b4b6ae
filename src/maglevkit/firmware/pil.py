"""Processor in the loop: the ATmega328P firmware, emulated cycle by cycle, on the plant.

:func:`pil` builds the firmware with the fixed-point (or float) export of a designed
controller, runs it in simavr in lockstep with the plant (:mod:`maglevkit.firmware.emulator`),
and compares the true position with the SIL run of the same exported code (compiled on
the host, :func:`maglevkit.export.load_c`, in :func:`maglevkit.sim.simulate`, with the
set-point rounded to the float the wire carries). The two differ only by what the
processor adds: its float arithmetic (none on the fixed path's controller), its integer
D/A scaling, and its time: in the board's no-delay mode (``delay_samples = 0``) the D/A
takes each command the tick's time after the A/D sampled, where SIL applies it at once
(:mod:`maglevkit.firmware.emulator`); with its one-sample latch both apply it at the next
period's start.

The run: the host says hello, configures onboard mode (the rig's control start, the run's
samples, the set-point), starts, and reads the telemetry; the board stops itself after
the last sample. Cycles per update are measured by the emulator, as the time the board's
timing pin is high: the whole tick, A/D read, controller, safety check and D/A write.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from maglevkit.errors import MaglevError
from maglevkit.export import load_c
from maglevkit.firmware.agreement import sil_bound
from maglevkit.firmware.build import build, default_precision
from maglevkit.firmware.emulator import F_CPU, Emulator, PlantBridge, aref_mv
from maglevkit.rt import protocol
from maglevkit.sim import Scenario, simulate
from maglevkit.sim.scenario import sample_index

#: Emulated cycles the board gets to boot before the host speaks, and after the run.
_BOOT_CYCLES = F_CPU // 100
#: Cycles the emulator runs between two looks at the telemetry.
_CHUNK = F_CPU // 20


@dataclass(frozen=True)
class PilResult:
    """A PIL run against its SIL twin.

    Attributes
    ----------
    controller : str
    precision : str
        The export the board ran: ``"fixed"`` or ``"float"``.
    max_abs_dz_m : float
        The largest |z_PIL - z_SIL| of the true position over the run's samples, m.
    bound_m : float
        The stated bound, m (:func:`maglevkit.firmware.agreement.sil_bound`): one A/D
        code of position at the set-point, plus what a compensated rig's whole-code
        compensation and the no-delay mode's tick time can add.
    cycles : numpy.ndarray (k,)
        CPU cycles of each tick of the run, measured by the emulator.
    overruns : int
        Ticks that ran into the next period (the firmware's count).
    stop_reason : str
        How the board ended the run (``completed`` for a good run).
    dropped : dict of str to int
        The host's receive counters (:class:`maglevkit.rt.protocol.Reader`) and the board's.
    z_pil, z_sil : numpy.ndarray (n,)
        The true position at each sample, m.
    u_pil, u_sil : numpy.ndarray (n,)
        The command computed at each sample, A (the board's from its telemetry).
    """

    controller: str
    precision: str
    max_abs_dz_m: float
    bound_m: float
    cycles: np.ndarray
    overruns: int
    stop_reason: str
    dropped: dict[str, int] = field(default_factory=dict)
    z_pil: np.ndarray = field(default_factory=lambda: np.zeros(0))
    z_sil: np.ndarray = field(default_factory=lambda: np.zeros(0))
    u_pil: np.ndarray = field(default_factory=lambda: np.zeros(0))
    u_sil: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def summary(self) -> dict[str, Any]:
        """The keys of ``maglev pil --json``."""
        c = self.cycles
        return {
            "controller": self.controller,
            "precision": self.precision,
            "max_abs_dz_m": self.max_abs_dz_m,
            "bound_m": self.bound_m,
            "cycles_per_update": {
                "min": int(c.min()),
                "mean": float(c.mean()),
                "max": int(c.max()),
            },
            "us_per_update_at_16MHz": {
                "min": float(c.min() / F_CPU * 1e6),
                "mean": float(c.mean() / F_CPU * 1e6),
                "max": float(c.max() / F_CPU * 1e6),
            },
            "overruns": self.overruns,
            "stop_reason": self.stop_reason,
        }


def answers_as(hello: protocol.Message | None, name: str) -> bool:
    """Whether ``hello`` (a ``hello_reply``, or None) names the controller ``name``: the
    board sends the first 12 bytes of its ``MC_NAME``, NUL-padded (docs/protocol.md)."""
    if hello is None:
        return False
    sent = hello.fields["controller"]
    return sent.rstrip(b"\0") == name.encode()[: len(sent)]


def _frames(reader: protocol.Reader, data: bytearray) -> list[protocol.Message]:
    msgs = reader.feed(bytes(data))
    data.clear()
    return msgs


def pil(
    rig: Any,
    controller: Any,
    *,
    duration: float = 2.0,
    setpoint: float = 1.5e-3,
    workdir: str | Path | None = None,
    rig_label: str = "Rig.paper()",
    specs: Any = None,
    precision: str | None = None,
) -> PilResult:
    """Run ``controller`` on the emulated ATmega328P against the plant, and against SIL.

    Parameters
    ----------
    rig : maglevkit.plant.Rig
        The plant and the board's converters (quantizing, 12-bit A/D and D/A). Its sensor
        noise is used as it is; with noise the two runs part by design, so compare on a
        noise-free rig.
    controller : maglevkit.control.base.Controller
        A designed controller (one parameter set).
    duration : float
        Emulated run time, s (> the rig's control start).
    setpoint : float
        The set-point, m, stepped at the control start.
    workdir : path-like, optional
        Where to build (default: a temporary folder, removed afterwards).
    precision : {"fixed", "float"}, optional
        The export the firmware runs (default the AVR build's:
        :func:`maglevkit.firmware.build.default_precision`).

    Returns
    -------
    PilResult
    """
    if duration <= rig.control_start:
        raise MaglevError(
            f"--duration must exceed the rig's control start {rig.control_start:g} s; "
            f"got {duration:g} s"
        )
    precision = precision or default_precision(controller)
    with tempfile.TemporaryDirectory(prefix="maglev-pil-") as tmp:
        root = Path(workdir) if workdir is not None else Path(tmp)
        products = build(
            controller, rig, root, rig_label=rig_label, specs=specs, precision=precision
        )
        ts = float(rig.sample_time)
        n = sample_index(duration, ts) + 1
        bridge = PlantBridge(rig)
        reader = protocol.Reader()
        received = bytearray()
        msgs: list[protocol.Message] = []
        cycles: list[int] = []
        running: list[int] = []  # the A/D samples of ticks that ran: the run's samples
        rise = None
        with Emulator(products.harness, products.avr_elf, aref_mv(rig)) as emu:

            def run_to(until: int) -> None:
                nonlocal rise
                for kind, cycle, value in emu.run(until, bridge.adc):
                    if kind == "D":
                        bridge.dac(cycle, value)
                    elif kind == "P":
                        if value:
                            rise = cycle
                            running.append(len(bridge.samples) - 1)
                        elif rise is not None:
                            cycles.append(cycle - rise)
                    elif kind == "U":
                        received.append(value)

            run_to(_BOOT_CYCLES)
            k_start = sample_index(float(rig.control_start), ts)
            emu.send_uart(
                protocol.encode("hello", 0)
                + protocol.encode(
                    "configure", 1, mode=0, control_start=k_start, n_samples=n, setpoint=setpoint
                )
                + protocol.encode("start", 2)
            )
            until = _BOOT_CYCLES
            limit = _BOOT_CYCLES + int((duration + 1.0) * F_CPU)
            stop = None
            while stop is None and until < limit:
                until += _CHUNK
                run_to(until)
                for m in _frames(reader, received):
                    msgs.append(m)
                    if m.name == "telemetry" and m.fields["stop_reason"] != 0:
                        stop = m.fields["stop_reason"]
            emu.send_uart(protocol.encode("stats_request", 3))
            run_to(until + _BOOT_CYCLES)
            msgs += _frames(reader, received)
        if stop is None:
            raise MaglevError("the emulated board never ended the run")
        hello = next((m for m in msgs if m.name == "hello_reply"), None)
        stats = next((m.fields for m in msgs if m.name == "stats"), {})
        if not answers_as(hello, controller.name):
            raise MaglevError("the emulated board did not answer hello with this controller")
        wire = float(np.float32(setpoint))  # the set-point as configure carries it
        sil = simulate(rig, load_c(products.gen), Scenario(duration=duration, setpoint=wire))
    z_pil = np.array([bridge.samples[j][1] for j in running[:n]])
    u_pil = np.full(n, np.nan)
    for m in msgs:
        if m.name == "telemetry" and m.fields["sample"] < n:
            u_pil[m.fields["sample"]] = m.fields["command"]
    z_sil = sil.z[0, : z_pil.size]
    tick_cycles = np.array(cycles[: n + 1], dtype=np.int64)
    u_sil = sil.u[0, :n]
    bound = sil_bound(
        rig,
        controller,
        setpoint,
        tau=float(tick_cycles.max()) / F_CPU,
        u_sil=u_sil,
        z_sil=z_sil,
    )
    return PilResult(
        controller=controller.name,
        precision=precision,
        max_abs_dz_m=float(np.max(np.abs(z_pil - z_sil))),
        bound_m=bound,
        cycles=tick_cycles,
        overruns=int(stats.get("overruns", 0)),
        stop_reason=protocol.FIRMWARE_STOPS.get(stop, str(stop)),
        dropped={
            **{f"host_{k}": v for k, v in reader.counts.items()},
            **{f"board_{k}": v for k, v in stats.items() if k in protocol.DROPS},
        },
        z_pil=z_pil,
        z_sil=z_sil,
        u_pil=u_pil,
        u_sil=u_sil,
    )
