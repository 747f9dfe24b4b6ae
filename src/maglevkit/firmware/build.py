"""Finding the firmware sources and building the images, the harness and the host library.

The C sources live in the repository's ``firmware/`` folder (``firmware/Makefile``). They
are found through ``$MAGLEV_FIRMWARE_DIR``, else beside the package's source tree (an
editable install or a checkout), else in the ``firmware/`` of the working directory or of
the nearest folder above it that has one (a notebook in a checkout's ``examples/``). A
build goes through ``make`` with the controller and the rig header generated here first,
so the specifications and the rig of the Python side are the ones compiled in.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from maglevkit.errors import MaglevError
from maglevkit.export import export_c
from maglevkit.export.affine import AFFINE_LAWS
from maglevkit.export.c import HEADER, SOURCE
from maglevkit.firmware.fixed_header import fixed_rig_header
from maglevkit.firmware.header import rig_header

#: The rig header's file name, and a fixed-point export's rig header.
RIG_HEADER, FIXED_HEADER = "maglev_rig.h", "maglev_fixed.h"



def default_precision(controller: Any) -> str:
    """The export the firmware is built with by default: fixed point for a law that has
    one (:data:`maglevkit.export.affine.AFFINE_LAWS`: within 200 us a tick on the
    ATmega328P, docs/firmware.md), float for the others."""
    return "fixed" if controller.name in AFFINE_LAWS else "float"

#: What each make target needs on the PATH, for a clear message when it is missing.
TOOLS = {
    "avr": ("avr-gcc", "avr-objcopy"),
    "stm32": ("arm-none-eabi-gcc",),
    "stm32-qemu": ("arm-none-eabi-gcc", "qemu-system-arm"),
    "harness": ("cc", "pkg-config"),
    "host": ("cc",),
    "arduino": ("avr-g++",),
}


def firmware_dir() -> Path:
    """The firmware source folder (module docstring).

    Raises
    ------
    MaglevError
        If none is found.
    """
    candidates = []
    if os.environ.get("MAGLEV_FIRMWARE_DIR"):
        candidates.append(Path(os.environ["MAGLEV_FIRMWARE_DIR"]))
    here = Path.cwd().resolve()
    candidates += [Path(__file__).resolve().parents[3] / "firmware",
                   *(folder / "firmware" for folder in (here, *here.parents))]
    for path in candidates:
        if (path / "core" / "fw.h").is_file():
            return path
    raise MaglevError(
        "the firmware sources (firmware/core/fw.h) are not here: run from a maglevkit "
        "checkout or set MAGLEV_FIRMWARE_DIR"
    )


def missing_tools(targets: tuple[str, ...]) -> list[str]:
    """The programs the make ``targets`` need that are not on the PATH."""
    names = {t for target in targets for t in TOOLS.get(target, ())} | {"make"}
    return sorted(n for n in names if shutil.which(n) is None)


def generate(
    controller: Any,
    rig: Any,
    out: Path,
    rig_label: str,
    specs: Any = None,
    precision: str | None = None,
) -> Path:
    """Write the export of ``controller`` in ``precision`` (default
    :func:`default_precision`) and the rig header into ``out`` (and ``maglev_fixed.h``
    for a fixed-point export)."""
    precision = precision or default_precision(controller)
    header = rig_header(rig, rig_label)
    exported = export_c(controller, precision=precision, rig_label=rig_label, specs=specs, rig=rig)
    exported.write(out)
    (out / RIG_HEADER).write_text(header, encoding="utf-8")
    if precision == "fixed":
        text = fixed_rig_header(controller, rig, rig_label)
        (out / FIXED_HEADER).write_text(text, encoding="utf-8")
    return out


@dataclass(frozen=True)
class Build:
    """The products of one build, under ``root``.

    Attributes
    ----------
    root : pathlib.Path
        The build folder (``BUILD`` of the Makefile).
    gen : pathlib.Path
        The generated controller and rig header.
    """

    root: Path
    gen: Path

    @property
    def avr_elf(self) -> Path:
        """The ATmega328P image."""
        return self.root / "avr" / "maglev.elf"

    @property
    def stm32_elf(self) -> Path:
        """The STM32F4 image."""
        return self.root / "stm32f4" / "maglev.elf"

    @property
    def stm32_qemu_elf(self) -> Path:
        """The STM32F4 image for QEMU (the converters on USART1)."""
        return self.root / "stm32f4-qemu" / "maglev.elf"

    @property
    def harness(self) -> Path:
        """The simavr lockstep harness."""
        return self.root / "harness" / "maglev-sim"

    @property
    def host_library(self) -> Path:
        """The firmware core built for the host."""
        return self.root / "host" / "libmaglev_fw.so"


def build(
    controller: Any,
    rig: Any,
    root: str | os.PathLike,
    targets: tuple[str, ...] = ("avr", "harness"),
    *,
    rig_label: str = "Rig.paper()",
    specs: Any = None,
    make_vars: dict[str, str] | None = None,
    precision: str | None = None,
) -> Build:
    """Generate the controller (in ``precision``) and rig header, then ``make``
    ``targets`` into ``root``.

    Raises
    ------
    MaglevError
        When a tool is missing (naming it and the Debian package set of ``.ci/run``) or
        the build fails (with make's last lines).
    """
    missing = missing_tools(targets)
    if missing:
        raise MaglevError(
            f"building {', '.join(targets)} needs {', '.join(missing)} on the PATH "
            "(Debian: gcc-avr avr-libc gcc-arm-none-eabi libnewlib-arm-none-eabi "
            "libsimavr-dev libelf-dev pkg-config, as .ci/run installs them)"
        )
    out = Build(Path(root).resolve(), Path(root).resolve() / "gen")
    out.gen.mkdir(parents=True, exist_ok=True)
    if not all((out.gen / f).is_file() for f in (HEADER, SOURCE, RIG_HEADER)):
        generate(controller, rig, out.gen, rig_label, specs, precision)
    args = [f"BUILD={out.root}", f"GEN={out.gen}", f"CONTROLLER={controller.name}"]
    args.append(f"PRECISION={precision or default_precision(controller)}")
    args += [f"{k}={v}" for k, v in (make_vars or {}).items()]
    done = subprocess.run(
        ["make", "--no-print-directory", "-C", str(firmware_dir()), *targets, *args],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        tail = " | ".join((done.stderr or done.stdout).strip().splitlines()[-3:])
        raise MaglevError(f"the firmware build failed: {tail}")
    return out
