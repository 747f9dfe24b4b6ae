"""Progress lines for long work, on stderr so that stdout stays machine-readable."""

from __future__ import annotations

import sys
import time


class Progress:
    """Print ``[k/n] label (elapsed s)`` lines as work advances.

    Parameters
    ----------
    total : int
        The number of steps expected.
    enabled : bool
        False silences it (for ``--json`` and for tests).
    """

    def __init__(self, total: int, enabled: bool = True, stream=None) -> None:
        self.total = max(int(total), 1)
        self.done = 0
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()

    def step(self, label: str) -> None:
        """Mark one step done and print a line for it."""
        self.done += 1
        if self.enabled:
            elapsed = time.perf_counter() - self.t0
            line = f"[{self.done}/{self.total}] {label} ({elapsed:.1f} s)"
            print(line, file=self.stream, flush=True)
