"""The memory budget's measure and check."""

import importlib.util
import os
import re
from pathlib import Path

import numpy as np
import pytest

from maglevkit import memory
from maglevkit.errors import MaglevError


def _own_measure():
    """``memory.resident`` as the module defines it (the suite's fixtures replace the
    module's attribute with a fresh process's measure)."""
    spec = importlib.util.spec_from_file_location("memory_as_defined", memory.__file__)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.resident


REAL_RESIDENT = _own_measure()


def vm_rss() -> int:
    """The kernel's other account of the resident memory: ``VmRSS`` of /proc/self/status."""
    text = Path("/proc/self/status").read_text()
    return int(re.search(r"^VmRSS:\s+(\d+) kB", text, re.M).group(1)) * 1024


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="Linux /proc only")
def test_resident_is_the_kernels_resident_set_and_follows_an_allocation():
    assert abs(REAL_RESIDENT() - vm_rss()) < memory.MB
    before = REAL_RESIDENT()
    block = np.ones(64 * memory.MB // 8)  # 64 MB, every page touched
    grown = REAL_RESIDENT() - before
    assert 60 * memory.MB < grown < 70 * memory.MB
    assert abs(REAL_RESIDENT() - vm_rss()) < memory.MB
    del block


@pytest.mark.skipif(not hasattr(os, "fork") or not Path("/proc/self/status").exists(),
                    reason="Linux /proc and fork only")
def test_a_forked_child_reads_its_own_resident_memory():
    REAL_RESIDENT()  # the parent's descriptor is open now
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: grows by 64 MB, and reports its reading against its VmRSS
        try:
            before = REAL_RESIDENT()
            block = np.ones(64 * memory.MB // 8)
            after = REAL_RESIDENT()
            os.write(write, f"{after - before} {after - vm_rss()} {block.size}".encode())
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read) as fh:
        grown, off, _ = map(int, fh.read().split())
    os.waitpid(pid, 0)
    assert 60 * memory.MB < grown < 70 * memory.MB  # the parent, waiting, did not grow
    assert abs(off) < memory.MB


def test_require_refuses_what_would_exceed_the_budget(monkeypatch):
    monkeypatch.setattr(memory, "resident", lambda: 100 * memory.MB)
    memory.require("a run", 411 * memory.MB, 512, "raise it")  # 511 MB: allowed
    with pytest.raises(MaglevError, match=r"needs about 513 MB .* budget of 512 MB; raise it"):
        memory.require("a run", 413 * memory.MB, 512, "raise it")
