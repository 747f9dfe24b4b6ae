"""The boards' period from the rig file's sample_time, and the on-chip A/D in the emulator.

The period: the smallest Timer1 divider whose whole ticks make the period exactly, checked
against the definition (cycles = divider x ticks, ticks within 16 bits), and the periods
the timer cannot make refused. In simavr, the MagnetoShield's image (5 ms, on-chip 10-bit
A/D on a 3.3 V AREF) samples every 80 000 cycles, and the code its A/D converts is, at
every sample, the code the host gave for that sample (a stale conversion would give the
previous one). Its images build for the Uno, bare and as a sketch; the STM32F4's refuses
its 10-bit A/D."""

from pathlib import Path

import pytest
from firmware_helpers import needs

from maglevkit.control.design import default_controllers
from maglevkit.errors import MaglevError
from maglevkit.firmware.build import build
from maglevkit.firmware.emulator import GRID_SLACK, Emulator, aref_mv
from maglevkit.firmware.header import rig_header
from maglevkit.firmware.period import F_CPU, TIMER1_PRESCALERS, board_period
from maglevkit.plant import Rig
from maglevkit.rt import protocol

SHIELD = Path(__file__).resolve().parents[2] / "examples" / "rigs" / "magnetoshield.toml"


@pytest.mark.parametrize(
    "ts, prescaler", [(1e-3, 1), (0.1e-3, 1), (4.096e-3, 1), (5e-3, 8), (10e-3, 8), (4.1e-3, 8)]
)
def test_the_smallest_divider_that_makes_the_period_exactly(ts, prescaler):
    p = board_period(ts)
    assert p.cycles == round(ts * F_CPU) and p.prescaler * p.ticks == p.cycles
    assert p.prescaler == prescaler and p.ticks <= 65536
    smaller = [d for d in TIMER1_PRESCALERS if d < p.prescaler]
    assert all(p.cycles % d or p.cycles // d > 65536 for d in smaller)


@pytest.mark.parametrize("ts", [1.0003e-3, 4.0960625e-3, 0.05e-3, 10.5e-3])
def test_a_period_off_the_timers_grid_is_refused(ts):
    """16004.8 cycles; 65537 cycles (above 16 bits, not a multiple of 8); too short; beyond
    the watchdog."""
    with pytest.raises(MaglevError, match=r"^sample_time must be from 0\.1 to 10 ms"):
        board_period(ts)


def test_the_rig_header_carries_the_period_and_the_output_mode():
    rig = Rig.from_toml(SHIELD)
    text = rig_header(rig, "magnetoshield.toml")
    for define in ("MR_PERIOD_CYCLES 80000u", "MR_TIMER1_PRESCALER 8u", "MR_TIMER1_TICKS 10000u",
                   "MR_DELAY_SAMPLES 0u", "MR_ADC_BITS 10", "MR_ADC_VREF_MV 3300u"):
        assert define in " ".join(text.split())
    with pytest.raises(MaglevError, match="^delay_samples must be 0 .* or 1 .*; got 2$"):
        rig_header(rig.with_(delay_samples=2), "x")
    for span in ({"adc.v_min": 0.5}, {"adc.v_max": 10.0}):
        with pytest.raises(MaglevError, match="^adc.v_min must be 0 V and adc.v_max from 1.1"):
            rig_header(rig.with_(**span), "x")


@needs("avr", "harness")
def test_the_on_chip_ad_reads_each_samples_code_every_5_ms(tmp_path):
    rig = Rig.from_toml(SHIELD).with_(**{"sensor.noise_std": 0.0})
    products = build(default_controllers(rig)["pd"], rig, tmp_path)
    given = []

    def answer(cycle):
        given.append(cycle)
        return 100 + 37 * len(given) % 500  # a new code each sample, inside the span

    with Emulator(products.harness, products.avr_elf, aref_mv(rig)) as emu:
        list(emu.run(F_CPU // 100, answer))
        emu.send_uart(
            protocol.encode("hello", 0)
            + protocol.encode("configure", 1, mode=0, control_start=1000, n_samples=40,
                              setpoint=3.5e-3)
            + protocol.encode("start", 2)
        )
        data = bytes(v for kind, _, v in emu.run(F_CPU // 4, answer) if kind == "U")
    tel = [m.fields for m in protocol.Reader().feed(data) if m.name == "telemetry"]
    gaps = [b - a for a, b in zip(given[:-1], given[1:], strict=True)]
    assert all(abs(gap - 80_000) <= GRID_SLACK for gap in gaps)
    assert len(given) >= 45 and len(tel) >= 30
    # the run's first sample is some sampling instant after the start frame: find it by its
    # code, then every later one must match
    codes = [100 + 37 * (j + 1) % 500 for j in range(len(given))]
    start = codes.index(tel[0]["adc_code"])
    assert all(t["adc_code"] == codes[start + t["sample"]] for t in tel)


@needs("avr", "arduino", "stm32")
def test_the_magnetoshield_builds_for_the_uno_and_the_stm32_says_why_not(tmp_path):
    """The shield sits on an Uno: the bare image and the Arduino sketch build with its
    5 ms period and on-chip A/D; the STM32F4 board has only 12-bit converters and its
    build says so."""
    rig = Rig.from_toml(SHIELD)
    pd = default_controllers(rig)["pd"]
    products = build(pd, rig, tmp_path / "uno", ("avr", "arduino"))
    assert products.avr_elf.is_file() and (products.root / "arduino" / "maglev.elf").is_file()
    with pytest.raises(MaglevError, match=r"adc\.bits = dac\.bits = 12"):
        build(pd, rig, tmp_path / "stm32", ("stm32",))
