"""``maglev design``: the default gains, closed-loop poles and stability margins."""

from __future__ import annotations

import argparse

import numpy as np

from maglevkit.errors import MaglevError
from maglevkit.validate import in_range


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``maglev design``."""
    p = subparsers.add_parser(
        "design",
        help="print the designed gains, closed-loop poles and margins",
        description="Design every controller on the sampled-data linearized loop of the "
        "paper's rig and print the gains (with units), the closed-loop poles (z and s "
        "planes) and the stability margins at the plant input.",
    )
    p.add_argument("--z0", default="1.0", metavar="MM", help="operating point, mm (default 1)")
    p.set_defaults(func=run)


def _pole(z: complex, s: complex) -> str:
    s_text = "-inf (z = 0)" if not np.isfinite(s.real) else f"{s.real:+.4g}{s.imag:+.4g}j"
    return f"    z = {z.real:+.6f}{z.imag:+.6f}j   s = {s_text} rad/s"


def run(args: argparse.Namespace) -> int:
    """Print the design for ``args.z0`` (mm)."""
    from maglevkit.control.design import rig_design
    from maglevkit.plant import Rig

    z0_mm = in_range("--z0", args.z0, 0.0, 5.0, "mm")
    if z0_mm <= 0.0:
        raise MaglevError(f"--z0 must be a number in (0, 5] mm; got {args.z0!r}")
    d = rig_design(Rig.paper(), z0_mm * 1e-3)
    print(f"operating point z0 = {d.z0 * 1e3:g} mm, i0 = {d.i0:.4f} A, Ts = {d.sample_time:g} s")
    print(f"plant: a = K_z/m = {d.a:.2f} 1/s^2, b = K_i/m = {d.b:.3f} m/(s^2 A)")
    print(f"open-loop poles: +/-{d.open_loop_pole:.2f} rad/s (unstable)")
    for name, loop in d.loops.items():
        print(f"\n[{name}] {'stable' if loop.stable else 'UNSTABLE'} closed loop")
        for key, (value, unit) in loop.gains.items():
            print(f"  {key} = {value:.6g} {unit}".rstrip())
        m = loop.margins
        print(
            f"  margins: gain x{m.gain_upper:.3g} up, x{m.gain_lower:.3g} down; "
            f"phase {m.phase:.3g} deg at {m.crossover:.4g} rad/s"
        )
        print("  closed-loop poles:")
        for z, s in zip(loop.poles_z, loop.poles_s, strict=True):
            print(_pole(z, s))
    return 0
