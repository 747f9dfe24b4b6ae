"""The fixed-point export's AVR multiply-accumulate (inline assembly) against its
definition: on the emulated ATmega328P, MC_MAC_ADD and MC_MAC_SUB give exactly
acc +- floor(sum of the byte products a_i k_j with i + j >= 3 of (x + 2^31) k, / 2^32),
the bits of the C reference SIL runs."""

import subprocess

import pytest
from firmware_helpers import needs

from maglevkit.export import export_c
from maglevkit.firmware.build import build, firmware_dir
from maglevkit.firmware.emulator import F_CPU, Emulator

pytestmark = needs("avr", "harness")

CONSTANTS = (43371, 42467328, 305397931, 2242831922, 4294967295)  # as mac_check.c
MASK = 2**32 - 1


def mulhi(a, b):
    """The definition: the high word of the byte products with i + j >= 3."""
    total = 0
    for i in range(4):
        for j in range(3 - i, 4):
            total += ((a >> 8 * i) & 255) * ((b >> 8 * j) & 255) << 8 * (i + j)
    return total >> 32


def test_avr_mac_matches_its_definition(tmp_path, board_rig, board_controllers):
    gen = tmp_path / "gen"
    export_c(board_controllers["pd"], precision="fixed", rig=board_rig).write(gen)
    elf = tmp_path / "mac.elf"
    subprocess.run(
        ["avr-gcc", "-std=c99", "-mmcu=atmega328p", "-O2", "-Wall", "-Wextra", "-Werror",
         f"-I{gen}", "-o", str(elf), str(firmware_dir() / "tools" / "mac_check.c")],
        check=True,
    )
    harness = build(board_controllers["pd"], board_rig, tmp_path / "b", ("harness",)).harness
    out = bytearray()
    with Emulator(harness, elf) as emu:
        for kind, _, value in emu.run(F_CPU // 10, lambda cycle: 0):
            if kind == "U":
                out.append(value)
    words = [int.from_bytes(out[k : k + 4], "little") for k in range(0, len(out), 4)]
    per_case = 2 + 2 * len(CONSTANTS)
    assert len(words) == 64 * per_case
    for c in range(64):
        acc, x, *got = words[c * per_case : (c + 1) * per_case]
        for n, k in enumerate(CONSTANTS):
            term = mulhi(x ^ 0x80000000, k)
            assert got[2 * n] == (acc + term) & MASK, (acc, x, k)
            assert got[2 * n + 1] == (acc - term) & MASK, (acc, x, k)
            exact = ((x - 2**32 if x >= 2**31 else x) + 2**31) * k >> 32
            assert exact - 4 < term <= exact  # within 4 of the exact product, from below


@pytest.mark.parametrize("k", CONSTANTS)
def test_definition_is_within_four_of_the_product(k):
    for a in (0, 1, 2**31, 2**32 - 1, 123456789):
        assert (a * k >> 32) - 4 < mulhi(a, k) <= a * k >> 32
