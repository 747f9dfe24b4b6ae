"""``maglev_rig.h``: what the firmware needs to know of the rig, generated from the rig file.

The A/D and D/A resolutions, the position of each A/D code the safety rules pass (the
sensor calibration as a table, widened by the codes the feedthrough compensation can
move a reading), the compensation in codes per ampere, the D/A code per ampere of the
amplifier,
the sample time and the boards' period (:mod:`maglevkit.firmware.period`), the output mode
(``delay_samples``), the host-loop timeout and the safety limits
(:func:`maglevkit.rt.safety.limits`, the fields of ``fs_limits`` in ``firmware/core/safety.h``
in order). Every constant has its unit; the file's head names the rig.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from maglevkit import __version__
from maglevkit.errors import MaglevError
from maglevkit.firmware import stop_bands
from maglevkit.firmware.period import board_period
from maglevkit.plant import kernels
from maglevkit.rt import safety

#: The boards' output modes, by the rig file's ``delay_samples``: 1, each command is latched
#: at the next period's start (exactly one sample of computation delay, on the timer's
#: grid); 0, it is written as soon as it is computed (the tick's time after the reading).
BOARD_DELAYS = (0, 1)

#: Host-loop mode: periods without a command frame after which the board writes 0 A and
#: stops (``host_timeout``). 5 ms is 0.2 time constants of the paper rig's open-loop pole
#: (39.7 rad/s), and five times the host's whole exchange budget of one period.
HOST_TIMEOUT_PERIODS = 5


def _f(x: float) -> str:
    """A float constant for C (``float`` on the board)."""
    text = f"{float(x)!r}f"
    return f"({text})" if text.startswith("-") else text


def dac_scaling(ap: Any, dac_step: float) -> tuple[float, float]:
    """The D/A code of a command as floor(amps * gain + offset): ``(gain, offset)``, the
    D/A's rounding to the nearest code with its span's low end and the amplifier's volts
    per ampere folded in (codes per A, codes)."""
    return ap[kernels.AP.volts_per_amp] / dac_step, 0.5 - ap[kernels.AP.dac_lo] / dac_step


def _dac_defines(ap: Any, dac_step: float) -> list[tuple[str, str, str]]:
    """``MR_DAC_CODES_PER_A`` and ``MR_DAC_OFFSET`` (:func:`dac_scaling`)."""
    gain, offset = dac_scaling(ap, dac_step)
    return [
        (
            "MR_DAC_CODES_PER_A",
            _f(gain),
            "D/A codes per ampere of command (volts per ampere / volts per code)",
        ),
        (
            "MR_DAC_OFFSET",
            _f(offset),
            "codes: 0.5 (round to nearest) less the span's low end in codes",
        ),
    ]


def compensation(rig: Any, lim: safety.Limits) -> tuple[float, int]:
    """The calibration's feedthrough compensation in A/D codes: ``(gamma, reach)``.

    The simulator calibrates ``v - comp u`` volts (:func:`maglevkit.plant.kernels
    .calibrate`, ``u`` the last command); on the board the A/D voltage is ``lo + c step``,
    so that is the voltage of the code ``c - gamma u``, ``gamma = comp / step`` codes per
    ampere. The board reads the position of ``c - round(gamma u)``, ``u`` the command
    it wrote at the previous sample (clamped to +-``peak_current``, as the loop's
    :func:`maglevkit.rt.safety.check` writes it), so the rounding moves the reading by at
    most half a code. ``reach`` is the most codes that shift can take (with one code for
    the float rounding); 0 without compensation.
    """
    sp = rig.sensor_params()
    step = (sp[kernels.SP.adc_hi] - sp[kernels.SP.adc_lo]) / sp[kernels.SP.adc_levels]
    gamma = float(sp[kernels.SP.comp]) / step
    if gamma == 0.0:
        return 0.0, 0
    return gamma, math.floor(abs(gamma) * float(np.float32(lim.peak_current)) + 0.5) + 1


def _compensation_defines(gamma: float) -> list[tuple[str, str, str]]:
    """``MR_COMPENSATION`` (0: the board reads the raw code) and its codes per ampere."""
    return [
        ("MR_COMPENSATION", "1" if gamma else "0", "1: feedthrough compensation on"),
        ("MR_COMP_CODES_PER_A", _f(gamma), "A/D codes of feedthrough per ampere of command"),
    ]


def position_table(
    rig: Any, lim: safety.Limits, reach: int = 0, exact: bool = False
) -> tuple[int, np.ndarray]:
    """The first code and the positions (k,) m of the A/D codes that pass the rail, span
    and window rules of ``lim``, widened by ``reach`` codes on each side (not below code 1;
    :func:`compensation`): each code's voltage calibrated in double as the simulator
    does (:func:`maglevkit.plant.kernels.calibrate`), rounded once to float (in double
    with ``exact``).

    The board reads a code's position from this table (a load, against some 550 cycles
    of float arithmetic on the ATmega328P), and it is the value a float controller gets
    in SIL. A code outside the table trips one of those rules, so the board clamps it to
    the table's ends without the position ever reaching the coil.
    """
    sp = rig.sensor_params()
    f = {k: float(np.float32(v)) for k, v in lim._asdict().items()}  # as fs_init has them
    lo = math.ceil(max(f["span_lo"], f["window_lo"], 1.0 if lim.adc_clips else 0.0))
    top = f["adc_top"] - 1.0 if lim.adc_clips else f["adc_top"]
    hi = math.floor(min(f["span_hi"], f["window_hi"], top))
    if hi < lo:
        raise MaglevError(
            f"the rig's A/D span and calibrated window must share a code; they leave [{lo}, {hi}]"
        )
    step = (sp[kernels.SP.adc_hi] - sp[kernels.SP.adc_lo]) / sp[kernels.SP.adc_levels]
    lo, hi = max(lo - reach, 1), hi + reach
    codes = np.arange(lo, hi + 1, dtype=float)
    y = [kernels.calibrate(sp, sp[kernels.SP.adc_lo] + c * step, 0.0) for c in codes]
    return lo, np.asarray(y) if exact else np.asarray(y, dtype=np.float32).astype(float)


def rig_header(rig: Any, rig_label: str, limits: safety.Limits | None = None) -> str:
    """The text of ``maglev_rig.h`` for ``rig``.

    Parameters
    ----------
    rig : maglevkit.plant.Rig
        Must quantize at both converters (a board has real ones).
    rig_label : str
        How the comment names the rig (its file, or ``Rig.paper()``).
    limits : maglevkit.rt.safety.Limits, optional
        Default ``safety.limits(rig)``.

    Raises
    ------
    MaglevError
        For a rig with an ideal (unquantized) A/D or D/A, a delay not in
        :data:`BOARD_DELAYS`, a sample time the boards' timers cannot make
        (:func:`maglevkit.firmware.period.board_period`), or a 10-bit (on-chip) A/D whose
        span does not start at 0 V.
    """
    if not (rig.adc.quantize and rig.dac.quantize):
        raise MaglevError(
            "firmware needs a rig whose A/D and D/A quantize (adc.quantize, dac.quantize = true)"
        )
    if rig.delay_samples not in BOARD_DELAYS:
        raise MaglevError(
            "delay_samples must be 0 (the board writes each command as soon as it is computed) "
            "or 1 (it latches it at the next period's start) for firmware; got "
            f"{rig.delay_samples}"
        )
    if rig.adc.bits == 10 and not (rig.adc.v_min == 0.0 and 1.1 <= rig.adc.v_max <= 5.0):
        raise MaglevError(
            "adc.v_min must be 0 V and adc.v_max from 1.1 to 5 V for the board's on-chip 10-bit "
            "A/D (it reads 0 V to its reference, on AREF, AVcc or the internal 1.1 V); got "
            f"{rig.adc.v_min:g} to {rig.adc.v_max:g} V"
        )
    period = board_period(float(rig.sample_time))
    ap = rig.actuator_params()
    lim = safety.limits(rig) if limits is None else limits
    gamma, reach = compensation(rig, lim)
    first, table = position_table(rig, lim, reach)
    dac_step = (ap[kernels.AP.dac_hi] - ap[kernels.AP.dac_lo]) / ap[kernels.AP.dac_levels]
    fields = []
    for name, value in lim._asdict().items():
        text = str(int(value)) + "u" if isinstance(value, int) else _f(value)
        fields.append(f"    {text}, /* {name} */")
    defines = [
        ("MR_SAMPLE_TIME", _f(rig.sample_time), "s"),
        ("MR_PERIOD_CYCLES", f"{period.cycles}u", "CPU cycles (16 MHz) per sample"),
        ("MR_TIMER1_PRESCALER", f"{period.prescaler}u", "CPU cycles per Timer1 tick (AVR)"),
        ("MR_TIMER1_TICKS", f"{period.ticks}u", "Timer1 ticks per sample (AVR: ICR1 + 1)"),
        (
            "MR_DELAY_SAMPLES",
            f"{rig.delay_samples}u",
            "1: the command latched at the next period's start; 0: written at once",
        ),
        ("MR_ADC_BITS", str(rig.adc.bits), "bits of the A/D"),
        ("MR_ADC_VREF_MV", f"{round(rig.adc.v_max * 1e3)}u", "mV: the A/D's reference (span top)"),
        ("MR_POSITION_FIRST", f"{first}u", "the first A/D code of the position table"),
        ("MR_POSITION_CODES", f"{len(table)}u", "codes in the position table"),
        *_compensation_defines(gamma),
        *_dac_defines(ap, dac_step),
        ("MR_DAC_BITS", str(rig.dac.bits), "bits of the D/A"),
        ("MR_DAC_LEVELS", f"{int(ap[kernels.AP.dac_levels])}u", "2**bits of the D/A"),
        (
            "MR_HOST_TIMEOUT_PERIODS",
            f"{HOST_TIMEOUT_PERIODS}u",
            "host-loop mode: periods without a command before 0 A",
        ),
    ]
    width = max(len(n) + len(v) for n, v, _ in defines)
    lines = [
        "/*",
        " * maglev_rig.h: the rig as the firmware sees it: converters, calibration, amplifier",
        f" * scaling and the safety limits. Generated by maglevkit {__version__} from the rig",
        f" * {rig_label} (maglevkit.firmware.header, maglevkit.rt.safety.limits).",
        " */",
        "#ifndef MAGLEV_RIG_H",
        "#define MAGLEV_RIG_H",
        "",
        *(f"#define {n} {v}{' ' * (width - len(n) - len(v))} /* {c} */" for n, v, c in defines),
        "",
        "/* m: the position of each A/D code from MR_POSITION_FIRST on, an initializer of a",
        " * float array (fw_position). */",
        "#define MR_POSITION_TABLE { \\",
        *(f"    {', '.join(_f(y) for y in table[k : k + 6])}, \\" for k in range(0, len(table), 6)),
        "}",
        "",
        "/* The safety limits, an initializer of fs_limits (firmware/core/safety.h). */",
        "#define MR_LIMITS { \\",
        *(f"{line} \\" for line in fields),
        "}",
        "",
        *stop_bands.header_lines(lim),
        "#endif /* MAGLEV_RIG_H */",
        "",
    ]
    return "\n".join(lines)
