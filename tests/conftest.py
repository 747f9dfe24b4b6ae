"""Suite-wide fixtures.

The memory budget (:mod:`maglevkit.memory`) counts the whole process: what it holds
already plus what a run will allocate. A test calls the commands in a pytest worker that
has run hundreds of tests before and holds their compiled kernels, figures and caches, so
its resident memory says nothing about the process a user's command runs in. Each test
therefore sees the resident memory of a fresh process that imported the commands and the
engine (measured once per worker, in a subprocess) plus what the worker has grown since
the test began, so a budget check in a test judges what it would judge on a user's machine.

The ``maglev`` command keeps designs on disk (:mod:`maglevkit.control.cache`); the suite
gives it a folder of its own, so no test reads or leaves designs in the user's cache.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from maglevkit import memory

#: A fresh process with what a command imports, printing its resident memory, bytes.
FRESH = (
    "import maglevkit.cli, maglevkit.sim.engine, maglevkit.experiments.paper, "
    "maglevkit.report.figures; from maglevkit.memory import resident; print(resident())"
)

#: The process's own measure, before the fixtures below replace it.
REAL_RESIDENT = memory.resident


@pytest.fixture(scope="session", autouse=True)
def design_cache_of_the_session(tmp_path_factory):
    """``$MAGLEV_CACHE_DIR`` set to a fresh folder for the session (commands run in this
    process and in subprocesses inherit it). Yields the folder."""
    folder = tmp_path_factory.mktemp("design-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MAGLEV_CACHE_DIR", str(folder))
        yield folder


@pytest.fixture(scope="session", autouse=True)
def resident_as_a_fresh_process():
    """memory.resident() as a fresh command process plus the growth since ``since["start"]``
    (reset by :func:`each_test_counts_from_its_start`); session-wide, so module and session
    fixtures that run commands see it too. Yields ``since``."""
    out = subprocess.run([sys.executable, "-c", FRESH], capture_output=True, text=True,
                         check=True, timeout=300)
    fresh = int(out.stdout.split()[-1])
    since = {"start": REAL_RESIDENT()}
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(memory, "resident", lambda: fresh + max(0, REAL_RESIDENT() - since["start"]))
        yield since


@pytest.fixture(autouse=True)
def each_test_counts_from_its_start(resident_as_a_fresh_process):
    """A test's growth counts from its own start."""
    resident_as_a_fresh_process["start"] = REAL_RESIDENT()
