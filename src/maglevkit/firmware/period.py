"""The boards' sample period, from the rig file's ``sample_time``.

Both boards run at 16 MHz. The ATmega328P makes its period with Timer1 (16 bits, TOP =
ICR1) on a clock divided by 1, 8, 64, 256 or 1024; the STM32F4 with TIM2 (32 bits,
undivided), which makes any whole number of cycles. A period must be a whole number of
the AVR timer's ticks, at most 10 ms (both watchdogs reset the board after 15 ms without
a tick) and at least 0.1 ms (the A/D's 50 us read window, firmware/avr/board.c, fits in
it). So up to 4.096 ms any whole number of 62.5 ns cycles, above it any multiple of 0.5 us.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from maglevkit.errors import MaglevError

#: Hz: the CPU clock of both boards (and of the emulators).
F_CPU = 16_000_000
#: Timer1's clock dividers (the ATmega328P's CS12..CS10), smallest first.
TIMER1_PRESCALERS = (1, 8, 64, 256, 1024)
#: Timer1 counts 16 bits: at most this many ticks a period.
TIMER1_TICKS_MAX = 65536
#: s: the longest and shortest period the boards take.
PERIOD_MAX, PERIOD_MIN = 10e-3, 0.1e-3


class BoardPeriod(NamedTuple):
    """One sample period as the boards make it.

    Attributes
    ----------
    cycles : int
        CPU cycles per period.
    prescaler : int
        Timer1's clock divider (the smallest that makes the period).
    ticks : int
        Timer1 ticks per period (ICR1 + 1): ``cycles = prescaler * ticks``.
    """

    cycles: int
    prescaler: int
    ticks: int


def board_period(sample_time: float) -> BoardPeriod:
    """The period of ``sample_time`` s on the boards (module docstring).

    Raises
    ------
    MaglevError
        In one line naming ``sample_time`` and the periods allowed, when the timers cannot
        make it exactly.
    """
    allowed = (
        f"sample_time must be from {PERIOD_MIN * 1e3:g} to {PERIOD_MAX * 1e3:g} ms, a whole "
        "number of 16 MHz cycles (62.5 ns) up to 4.096 ms or of 0.5 us above, for the boards' "
        f"timers (ATmega328P Timer1); got {sample_time * 1e3:.9g} ms"
    )
    cycles = round(sample_time * F_CPU)
    exact = math.isclose(cycles, sample_time * F_CPU, rel_tol=1e-9, abs_tol=1e-6)
    if not (exact and PERIOD_MIN * F_CPU <= cycles <= PERIOD_MAX * F_CPU):
        raise MaglevError(allowed)
    for prescaler in TIMER1_PRESCALERS:
        ticks, rest = divmod(cycles, prescaler)
        if rest == 0 and ticks <= TIMER1_TICKS_MAX:
            return BoardPeriod(cycles, prescaler, ticks)
    raise MaglevError(allowed)
