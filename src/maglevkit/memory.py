"""The memory budget: a run whose samples would not fit is refused before it starts.

The budget is the peak resident memory of the whole process, 512 MB by default
(:data:`BUDGET_MB`): a command checks that what the process holds already plus what a
run will allocate stays below it, and otherwise stops with one line naming the budget and
how to change it (``--memory-budget MB``), before any work or any write.
"""

from __future__ import annotations

import os
import resource

from maglevkit.errors import MaglevError

#: The default budget, MB (2**20 bytes), of a process's peak resident memory.
BUDGET_MB = 512

MB = 2**20


#: An open descriptor of this process's ``/proc/self/statm`` (None until the first read;
#: a forked child drops its parent's, see :func:`_forget_statm`).
_STATM: list[int | None] = [None]


def _forget_statm() -> None:
    """In a forked child: close the descriptor inherited from the parent (it reads the
    parent's pages), so the next :func:`resident` opens the child's own."""
    fd, _STATM[0] = _STATM[0], None
    if fd is not None:
        os.close(fd)


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_statm)


def resident() -> int:
    """The process's resident memory now, bytes (Linux ``/proc/self/statm``, read through a
    descriptor kept open: 2 us a read, 17 us with a file opened each time; elsewhere the
    peak so far, which is at least as much)."""
    try:
        if _STATM[0] is None:
            _STATM[0] = os.open("/proc/self/statm", os.O_RDONLY)  # not inherited by exec
        return int(os.pread(_STATM[0], 4096, 0).split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak if os.uname().sysname == "Darwin" else peak * 1024


def require(what: str, nbytes: float, budget_mb: float, how: str) -> None:
    """Refuse ``what`` if the process plus ``nbytes`` more would exceed ``budget_mb`` MB.

    Parameters
    ----------
    what : str
        The run, as the message names it (e.g. ``"a 3600 s simulation"``).
    nbytes : float
        What the run will allocate at its peak, bytes.
    budget_mb : float
        The budget, MB.
    how : str
        How to change it, for the message (e.g. ``"shorten --duration or raise
        --memory-budget MB"``).

    Raises
    ------
    MaglevError
        When ``resident() + nbytes > budget_mb`` MB.
    """
    need = resident() + float(nbytes)
    if need > budget_mb * MB:
        raise MaglevError(
            f"{what} needs about {need / MB:,.0f} MB of memory ({nbytes / MB:,.0f} MB for the "
            f"run itself), over the memory budget of {budget_mb:g} MB; {how}"
        )
