"""Wall-clock start-up of the ``maglev`` command against importing its libraries.

Run: ``python benchmarks/bench_cli.py [--repeats N]`` in the environment where ``maglev``
is installed. It prints the median wall time of each figure over N fresh processes and
its ratio to the peer, ``python -c "import numpy, scipy, matplotlib, control"`` timed in
the same run:

* ``maglev --help``;
* ``maglev rig`` (it builds and prints a rig with NumPy alone: no Numba, SciPy or
  python-control);
* ``maglev simulate --controller pd --setpoint 1 --duration 1``, a second call (the
  compiled kernels come from Numba's disk cache);
* the same command with empty caches (``NUMBA_CACHE_DIR`` and ``MAGLEV_CACHE_DIR`` set
  to a fresh folder), as the first call after an install: it compiles the kernels once
  and says so;
* with ``--reproduce``: ``maglev reproduce`` (full, figures included), a second call.

Beside each wall time it prints the CPU time (user + system) of the same processes: on a
shared machine the wall time grows with the load, the CPU time much less.

Each command runs in a temporary folder; the warm calls use the user's design cache
(``maglev`` keeps designs in ``~/.cache/maglevkit``), the cold ones a fresh one.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

PEER = [sys.executable, "-c", "import numpy, scipy, matplotlib, control"]
HELP = [sys.executable, "-m", "maglevkit", "--help"]
RIG = [sys.executable, "-m", "maglevkit", "rig"]
SIMULATE = [sys.executable, "-m", "maglevkit", "simulate", "--controller", "pd",
            "--setpoint", "1", "--duration", "1"]
REPRODUCE = [sys.executable, "-m", "maglevkit", "reproduce", "--out", "report"]


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def wall(cmd: list[str], cwd: str, env: dict[str, str]) -> tuple[float, float, str]:
    """Wall time and CPU time of one run of ``cmd``, s, and its standard error (it must
    succeed)."""
    cpu0, t0 = _children_cpu(), time.perf_counter()
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    elapsed, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr}")
    return elapsed, cpu, done.stderr


def median_wall(cmd: list[str], repeats: int, cwd: str, env: dict[str, str]) -> tuple[float, float]:
    """Median wall time and median CPU time of ``repeats`` runs of ``cmd``, s."""
    runs = [wall(cmd, cwd, env)[:2] for _ in range(repeats)]
    return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="processes per figure")
    parser.add_argument("--no-cold", action="store_true", help="skip the first-call figure")
    parser.add_argument("--reproduce", action="store_true",
                        help="also time maglev reproduce (a second call; about a minute each)")
    args = parser.parse_args()
    env = dict(os.environ)
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as work:
        wall(SIMULATE, work, env)  # fills the caches, so the timed calls are second calls
        peer = median_wall(PEER, args.repeats, work, env)
        rows = [
            ("peer: python -c 'import numpy, scipy, matplotlib, control'", peer, ""),
            ("maglev --help", median_wall(HELP, args.repeats, work, env), "<= 0.3 s"),
            ("maglev rig", median_wall(RIG, args.repeats, work, env), "NumPy only"),
            ("maglev simulate ... --duration 1, second call",
             median_wall(SIMULATE, args.repeats, work, env), "<= 1.5x peer"),
        ]
        said = ""
        if not args.no_cold:
            colds = []
            for _ in range(max(1, args.repeats // 2)):
                with tempfile.TemporaryDirectory() as cache:
                    fresh = {**env, "NUMBA_CACHE_DIR": cache, "MAGLEV_CACHE_DIR": cache}
                    colds.append(wall(SIMULATE, work, fresh))
                    said = colds[-1][2]
            rows.append(("the same, first call (empty caches)",
                         (statistics.median(c[0] for c in colds),
                          statistics.median(c[1] for c in colds)), "<= 15 s"))
        if args.reproduce:
            wall(REPRODUCE, work, env)
            rows.append(("maglev reproduce (full), second call",
                         median_wall(REPRODUCE, max(1, args.repeats // 2), work, env), "<= 10 s"))
    print(f"load average (1 min) at the start {load0:.1f}, at the end "
          f"{os.getloadavg()[0]:.1f} (2 cores)")
    print(f"{'figure':52s} {'wall':>8s} {'/ peer':>7s} {'CPU':>8s} {'/ peer':>7s}  target")
    for name, (seconds, cpu), target in rows:
        print(f"{name:52s} {seconds:7.2f}s {seconds / peer[0]:6.2f}x {cpu:7.2f}s "
              f"{cpu / peer[1]:6.2f}x  {target}")
    if not args.no_cold:
        notes = [line for line in said.splitlines() if "compil" in line]
        print("the first call said:", notes[0] if notes else "(nothing about compiling)")


if __name__ == "__main__":
    main()
