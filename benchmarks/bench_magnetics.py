"""Force on the paper's magnet at 100 positions along z: maglevkit vs ``magpylib.getFT``.

Both compute F = (m . grad) B over a meshed cylinder in the field of the paper's 456 square
turns, fed as the same straight filaments (Magpylib: one closed ``Polyline`` per turn, the
magnet a ``Cylinder`` on a 100-position path, so Magpylib vectorizes over the path).
"Equal accuracy": Magpylib's error at ``--meshing`` cells is measured against a converged
reference (maglevkit at resolutions 16 and 24, Richardson-extrapolated for the midpoint
rule's h^2 error); maglevkit then uses the coarsest cloud whose error is no larger.
Both are timed in the same run; the medians and their ratio are printed.

Run: ``python benchmarks/bench_magnetics.py [--meshing 200] [--repeat 3]`` (about 6 min,
nearly all of it Magpylib's).
"""

from __future__ import annotations

import argparse
import statistics
import time

import magpylib as magpy
import numba
import numpy as np

from maglevkit.magnetics import (
    CylinderMagnet,
    SquareSolenoid,
    axial_force_per_amp,
    centres_on_axis,
    magnet_force,
)

CURRENT = 0.5


def _median_time(fn, repeat: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def _relative_error(force: np.ndarray, reference: np.ndarray) -> float:
    return float(np.max(np.abs(force[:, 2] - reference) / np.abs(reference)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--meshing", type=int, default=200, help="Magpylib's target cells")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs of each (median)")
    args = parser.parse_args()

    coil = SquareSolenoid.paper()
    gaps = np.linspace(1e-3, 20e-3, 100)
    centres = centres_on_axis(coil, CylinderMagnet.paper(), gaps)

    def ours(resolution):
        return magnet_force(coil, CylinderMagnet.paper(resolution=resolution), centres, CURRENT)[0]

    fine, finer = (
        CURRENT * axial_force_per_amp(coil, CylinderMagnet.paper(resolution=n), gaps)
        for n in (16, 24)
    )
    reference = (24**2 * finer - 16**2 * fine) / (24**2 - 16**2)

    starts, _ = coil.segments()
    turns = [
        magpy.current.Polyline(current=CURRENT, vertices=np.vstack([t, t[:1]]))
        for t in starts.reshape(-1, 4, 3)
    ]
    magnetization = CylinderMagnet.paper().magnetization
    cylinder = magpy.magnet.Cylinder(
        dimension=(10e-3, 5e-3), magnetization=(0, 0, magnetization), position=centres
    )

    def theirs():
        return magpy.getFT(turns, cylinder, meshing=args.meshing)[0].sum(axis=0)

    t_theirs, f_theirs = _median_time(theirs, args.repeat)
    err_theirs = _relative_error(f_theirs, reference)

    resolution = next(n for n in range(1, 25) if _relative_error(ours(n), reference) <= err_theirs)
    magnet = CylinderMagnet.paper(resolution=resolution)
    t_ours, f_ours = _median_time(
        lambda: magnet_force(coil, magnet, centres, CURRENT)[0], args.repeat
    )
    t_axial, phi = _median_time(lambda: axial_force_per_amp(coil, magnet, gaps), args.repeat)
    err_ours = _relative_error(f_ours, reference)

    print(f"threads: {numba.get_num_threads()}; 100 centres, gaps 1-20 mm, {coil.n_turns} turns")
    print(
        f"magpylib {magpy.__version__} getFT, meshing={args.meshing}: "
        f"median {t_theirs:.3f} s, max rel. error {err_theirs:.2e}"
    )
    print(
        f"maglevkit magnet_force, resolution={resolution} ({magnet.cloud()[0].shape[0]} "
        f"dipoles): median {t_ours:.3f} s, max rel. error {err_ours:.2e}"
    )
    print(
        f"maglevkit axial_force_per_amp (same cloud): median {t_axial:.3f} s, "
        f"max rel. error {_relative_error(CURRENT * phi[:, None] * [0, 0, 1], reference):.2e}"
    )
    print(
        f"ratio magpylib / maglevkit: {t_theirs / t_ours:.0f}x (magnet_force), "
        f"{t_theirs / t_axial:.0f}x (axial_force_per_amp)"
    )


if __name__ == "__main__":
    main()
