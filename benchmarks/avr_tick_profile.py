"""Where a tick's cycles go on the ATmega328P, piece by piece, in simavr.

``python benchmarks/avr_tick_profile.py [--precision fixed|float] [NAME ...]`` builds
``firmware/tools/profile.c`` with each controller's export (default fixed, as the AVR
build) and the paper-board rig, runs it in the lockstep harness, and prints the cycles (and
us at 16 MHz) of a float multiply, add and divide, the position of an A/D code, the
controller's update, the safety rules (a calm code, and codes at the support and at the face
with 0.36 A held), the D/A code and the whole ``fw_tick`` (the integer
position, update and D/A code with a fixed-point export): the median of the last three of
four repeats (the first starts from the reset state).
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from maglevkit.control.design import default_controllers
from maglevkit.firmware.build import build, firmware_dir, generate
from maglevkit.firmware.emulator import F_CPU, Emulator
from maglevkit.plant import Rig

PIECES = (
    "float multiply",
    "float add",
    "float divide",
    "fw_position",
    "mc_update",
    "fs_check",
    "fs_check support",
    "fs_check face",
    "fw_dac_code",
    "fw_tick",
)
AVR_FLAGS = [
    "-std=c99",
    "-mmcu=atmega328p",
    "-DF_CPU=16000000UL",
    "-DFW_BOARD=1",
    "-O2",
    "-ffp-contract=off",
]


def profile(
    name: str, controller, rig, harness: Path, root: Path, precision: str
) -> np.ndarray:
    """The cycles of each piece for ``controller``: (repeats, pieces)."""
    fw = firmware_dir()
    gen = generate(controller, rig, root / name, "rigs/paper-board.toml", precision=precision)
    elf = root / f"{name}.elf"
    core = [str(fw / "core" / f) for f in ("fw.c", "protocol.c", "safety.c")]
    subprocess.run(
        [
            "avr-gcc",
            *AVR_FLAGS,
            f"-I{fw / 'core'}",
            f"-I{gen}",
            "-o",
            str(elf),
            str(fw / "tools" / "profile.c"),
            *core,
            str(gen / "maglev_controller.c"),
            "-lm",
        ],
        check=True,
    )
    widths, rise = [], None
    with Emulator(harness, elf) as emu:
        for kind, cycle, level in emu.run(F_CPU // 10, lambda c: 0):
            if kind == "P" and level:
                rise = cycle
            elif kind == "P" and rise is not None:
                widths.append(cycle - rise)
    return np.array(widths).reshape(-1, len(PIECES))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=["pd", "mpd", "tdc", "tdc-fd", "tdc-obs-rate"])
    parser.add_argument("--precision", default="fixed", choices=("fixed", "float"))
    args = parser.parse_args()
    rig = Rig.from_toml(firmware_dir() / "rigs" / "paper-board.toml")
    controllers = default_controllers(rig)
    with tempfile.TemporaryDirectory(prefix="maglev-profile-") as tmp:
        root = Path(tmp)
        harness = build(controllers["pd"], rig, root / "build", ("harness",)).harness
        print(f"{'piece':16s}" + "".join(f"{n:>20s}" for n in args.names))
        table = {
            n: np.median(
                profile(n, controllers[n], rig, harness, root, args.precision)[1:], axis=0
            )
            for n in args.names
        }
        for k, piece in enumerate(PIECES):
            cells = "".join(
                f"{table[n][k]:>9.0f} ({table[n][k] / F_CPU * 1e6:5.1f} us)" for n in args.names
            )
            print(f"{piece:16s}{cells}")


if __name__ == "__main__":
    main()
