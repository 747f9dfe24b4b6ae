"""Clocks for the real-time loop: the wall clock, and a fake one for tests.

A clock has two methods, both in seconds on one monotonic time axis:

- ``now() -> float``: the current time, s;
- ``sleep_until(t)``: return at time ``t`` s or as soon after it as possible (at once if
  ``t`` has passed).

:class:`PerfClock` is ``time.perf_counter`` with a sleep-then-spin wait;
:class:`FakeClock` never sleeps: time moves only when the loop waits or a test advances it.
"""

from __future__ import annotations

import time
from typing import Protocol

from maglevkit.validate import non_negative


class Clock(Protocol):
    """What :func:`maglevkit.rt.loop.run` and :class:`~maglevkit.rt.io.SimulatedIO` need."""

    def now(self) -> float:
        """The current time, s."""

    def sleep_until(self, t: float) -> None:
        """Return at ``t`` s, or at once if ``t`` has passed."""


class PerfClock:
    """The wall clock: ``time.perf_counter``, s, and an absolute-deadline wait.

    Parameters
    ----------
    spin : float
        The last ``spin`` s before a deadline are spent polling ``perf_counter`` instead
        of in ``time.sleep``, whose wake-up is late by tens of microseconds to a
        millisecond depending on the operating system. Default 2e-4 s; 0 never polls.
    """

    def __init__(self, spin: float = 2e-4) -> None:
        self.spin = non_negative("spin", spin)

    def now(self) -> float:
        """``time.perf_counter()``, s."""
        return time.perf_counter()

    def sleep_until(self, t: float) -> None:
        """Sleep until ``spin`` s before ``t`` s, then poll until ``t``."""
        rest = t - time.perf_counter() - self.spin
        if rest > 0:
            time.sleep(rest)
        while time.perf_counter() < t:
            pass


class FakeClock:
    """A clock that never sleeps, for tests: waiting jumps to the deadline.

    Parameters
    ----------
    start : float
        The initial time, s.
    """

    def __init__(self, start: float = 0.0) -> None:
        self.t = float(start)

    def now(self) -> float:
        """The fake time, s."""
        return self.t

    def sleep_until(self, t: float) -> None:
        """Jump to ``t`` s if it is later than now; otherwise return at once."""
        self.t = max(self.t, float(t))

    def advance(self, dt: float) -> None:
        """Let ``dt`` s pass, e.g. a slow computation in a test."""
        self.t += non_negative("dt", dt)
