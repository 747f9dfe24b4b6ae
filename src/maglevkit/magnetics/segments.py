"""Closed-form Biot–Savart field and field gradient of finite straight current filaments.

For a filament from ``a`` to ``b`` carrying current ``I`` and a point ``r``, with
``r1 = r - a``, ``r2 = r - b``, ``R1 = |r1|``, ``R2 = |r2|``:

.. math::

    \\mathbf B = \\frac{\\mu_0 I}{4\\pi}\\,(\\mathbf r_1 \\times \\mathbf r_2)\\,f,
    \\qquad f = \\frac{R_1 + R_2}{R_1 R_2\\,(R_1 R_2 + \\mathbf r_1\\cdot\\mathbf r_2)}.

This form is exact on the filament's axial extension (there ``r1 x r2 = 0`` and the
denominator is ``2 R1^2 R2^2``), where the textbook ``cos(theta1) - cos(theta2)`` form
loses digits. Beside the filament, ``R1 R2 + r1.r2`` cancels; it is then evaluated as
``|r1 x r2|^2 / (R1 R2 - r1.r2)``, which is the same number without the cancellation.

The Jacobian ``G[i, j] = dB_i/dx_j`` is the derivative of that closed form:

.. math::

    G = \\frac{\\mu_0 I}{4\\pi}\\left([\\mathbf d]_\\times f
        + (\\mathbf r_1 \\times \\mathbf r_2)\\,(\\nabla f)^T\\right),\\quad
    \\nabla f = f\\left[(\\hat r_1 + \\hat r_2)\\left(\\frac{1}{R_1+R_2}
        - \\frac{R_1+R_2}{Q}\\right) - \\frac{\\mathbf r_1}{R_1^2}
        - \\frac{\\mathbf r_2}{R_2^2}\\right],

with ``d = b - a``, ``Q = R1 R2 + r1.r2`` and ``[d]x`` the cross-product matrix of ``d``.

Regularization
--------------
A filament's field diverges as ``1/rho`` at distance ``rho`` from it. A point within
``CORE_RELATIVE * |b - a|`` of a filament (of the closed segment, endpoints included)
receives no field and no gradient from that filament; every other point gets the exact
closed form, which is finite. So the result is finite everywhere and never NaN: on a
filament it is the field of the other filaments. Inside a winding made of filaments the
field is the exact field of those filaments (large near each one, as for any line
current), not the field of a distributed current density.

The kernel is compiled with Numba and loops over all point–segment pairs in one pass,
in parallel over points; it needs memory for the output only (no ``N x S`` temporaries).
"""

from __future__ import annotations

import numba
import numpy as np

from maglevkit import validate
from maglevkit.errors import MaglevError
from maglevkit.layout import Layout

#: mu_0 / (4 pi) in T m / A (the SI value of mu_0 = 4 pi 1e-7 N/A^2, as in the paper).
MU0_OVER_4PI = 1e-7

#: Radius, relative to the segment's length, inside which a segment contributes nothing.
CORE_RELATIVE = 1e-9


#: A point's, a field's or a gradient row's Cartesian components.
XYZ = Layout("xyz", [("x", "", "x component"), ("y", "", "y component"),
                     ("z", "", "z component")]).index

#: The kernel's row of one segment.
SEGMENT = Layout(
    "segment",
    [
        ("ax", "m", "start, x"),
        ("ay", "m", "start, y"),
        ("az", "m", "start, z"),
        ("dx", "m", "d = end - start, x"),
        ("dy", "m", "d = end - start, y"),
        ("dz", "m", "d = end - start, z"),
        ("core2", "m^2", "the squared core radius CORE_RELATIVE |d|"),
        ("bound2", "m^4", "the squared core * length: the bound on |r1 x r2|^2"),
        ("weight", "T m", "mu0/4pi * I"),
    ],
)
SEG = SEGMENT.index


#: LLVM flags for the kernel: reassociation lets the compiler vectorize the sums over
#: segments; no flag assumes away NaN or infinity, and every division is exact IEEE.
_FASTMATH = {"reassoc", "contract", "arcp", "nsz"}


@numba.njit(cache=True, parallel=True, error_model="numpy", fastmath=_FASTMATH)
def _kernel(points, seg, with_gradient, out_b, out_g):
    """Accumulate B (N, 3) and, if ``with_gradient``, G (N, 3, 3) into the outputs.

    ``seg`` (9, S) holds one :data:`SEGMENT` column per segment: start,
    ``d = end - start``, the squared core radius, the squared ``core * length`` (the bound
    on ``|r1 x r2|^2``) and ``mu0/4pi * I``; each quantity's row is contiguous, so the loop
    over segments runs in SIMD lanes (5x faster than one row per segment). The loop is
    branch-free: a pair inside the core gets safe placeholder values and a zero weight, so
    nothing there can become NaN.
    """
    n_points = points.shape[0]
    n_segments = seg.shape[1]
    for n in numba.prange(n_points):
        px = points[n, XYZ.x]
        py = points[n, XYZ.y]
        pz = points[n, XYZ.z]
        b0 = b1 = b2 = 0.0
        g00 = g01 = g02 = g10 = g11 = g12 = g20 = g21 = g22 = 0.0
        for s in range(n_segments):
            ax = px - seg[SEG.ax, s]
            ay = py - seg[SEG.ay, s]
            az = pz - seg[SEG.az, s]
            dx = seg[SEG.dx, s]
            dy = seg[SEG.dy, s]
            dz = seg[SEG.dz, s]
            bx = ax - dx
            by = ay - dy
            bz = az - dz
            r1s = ax * ax + ay * ay + az * az
            r2s = bx * bx + by * by + bz * bz
            cx = ay * bz - az * by
            cy = az * bx - ax * bz
            cz = ax * by - ay * bx
            cross2 = cx * cx + cy * cy + cz * cz
            dot = ax * bx + ay * by + az * bz
            outside = dot >= 0.0
            core2 = seg[SEG.core2, s]
            ok = r1s > core2 and r2s > core2 and (outside or cross2 > seg[SEG.bound2, s])
            r1 = np.sqrt(r1s) if ok else 1.0
            r2 = np.sqrt(r2s) if ok else 1.0
            prod = r1 * r2
            # Q = R1 R2 + r1.r2 = num / den, without cancellation on either side.
            num = (prod + dot if outside else cross2) if ok else 1.0
            den = 1.0 if outside or not ok else prod - dot
            rsum = r1 + r2
            inv = 1.0 / (prod * num)
            f = (seg[SEG.weight, s] if ok else 0.0) * rsum * den * inv
            b0 += cx * f
            b1 += cy * f
            b2 += cz * f
            if with_gradient:
                h = 1.0 / rsum - rsum * den * prod * inv
                ir1 = 1.0 / r1
                ir2 = 1.0 / r2
                w1 = f * (h - ir1) * ir1
                w2 = f * (h - ir2) * ir2
                fx = w1 * ax + w2 * bx
                fy = w1 * ay + w2 * by
                fz = w1 * az + w2 * bz
                g00 += cx * fx
                g01 += cx * fy - dz * f
                g02 += cx * fz + dy * f
                g10 += cy * fx + dz * f
                g11 += cy * fy
                g12 += cy * fz - dx * f
                g20 += cz * fx - dy * f
                g21 += cz * fy + dx * f
                g22 += cz * fz
        out_b[n, XYZ.x] = b0
        out_b[n, XYZ.y] = b1
        out_b[n, XYZ.z] = b2
        if with_gradient:
            out_g[n, XYZ.x, XYZ.x] = g00
            out_g[n, XYZ.x, XYZ.y] = g01
            out_g[n, XYZ.x, XYZ.z] = g02
            out_g[n, XYZ.y, XYZ.x] = g10
            out_g[n, XYZ.y, XYZ.y] = g11
            out_g[n, XYZ.y, XYZ.z] = g12
            out_g[n, XYZ.z, XYZ.x] = g20
            out_g[n, XYZ.z, XYZ.y] = g21
            out_g[n, XYZ.z, XYZ.z] = g22


def _pack(starts: np.ndarray, ends: np.ndarray, currents: np.ndarray) -> np.ndarray:
    """The kernel's per-segment table (9, S), one :data:`SEGMENT` column each."""
    d = ends - starts
    length = np.sqrt((d * d).sum(axis=1))
    core = CORE_RELATIVE * length
    rows = SEGMENT.pack_rows({
        "ax": starts[:, 0], "ay": starts[:, 1], "az": starts[:, 2],
        "dx": d[:, 0], "dy": d[:, 1], "dz": d[:, 2],
        "core2": core**2, "bound2": (core * length) ** 2, "weight": MU0_OVER_4PI * currents,
    })
    return np.ascontiguousarray(rows.T)


def _inputs(points, starts, ends, currents):
    """Validated points (N, 3), the packed segment table and whether one (3,) point was given."""
    pts, single = validate.points("points", points)
    starts = validate.finite_array("starts", starts, (None, 3))
    ends = validate.finite_array("ends", ends, (None, 3))
    if ends.shape != starts.shape:
        raise MaglevError(
            f"ends must have the shape of starts {starts.shape}; got shape {ends.shape}"
        )
    currents = validate.finite_array("currents", currents)
    if currents.ndim == 0:
        currents = np.full(starts.shape[0], float(currents))
    if currents.shape != (starts.shape[0],):
        raise MaglevError(
            f"currents must be a number or have shape ({starts.shape[0]},), one per segment; "
            f"got shape {currents.shape}"
        )
    return np.ascontiguousarray(pts), _pack(starts, ends, currents), single


def field_and_gradient(points, starts, ends, currents, with_gradient=True):
    """B (N, 3) in T and, if ``with_gradient``, G (N, 3, 3) in T/m, else None.

    The shared entry point of :func:`segment_field` and :func:`segment_field_gradient`,
    for callers that need both at once (one pass over the pairs). Inputs as there; a
    single (3,) point gives B (3,) and G (3, 3).
    """
    pts, seg, single = _inputs(points, starts, ends, currents)
    out_b = np.empty((pts.shape[0], 3))
    out_g = np.empty((pts.shape[0] if with_gradient else 0, 3, 3))
    _kernel(pts, seg, with_gradient, out_b, out_g)
    grad = out_g if with_gradient else None
    if single:
        return out_b[0], (grad[0] if with_gradient else None)
    return out_b, grad


def segment_field(points, starts, ends, currents):
    """Magnetic flux density of straight current filaments (closed-form Biot–Savart).

    Parameters
    ----------
    points : array_like, shape (N, 3) or (3,)
        Observation points, m.
    starts, ends : array_like, shape (S, 3)
        Start and end of each filament, m; current flows from start to end.
    currents : float or array_like, shape (S,)
        Current in each filament, A (a number applies to all).

    Returns
    -------
    B : ndarray, shape (N, 3) or (3,)
        Sum of the filaments' fields, T. A point within ``CORE_RELATIVE`` times a
        filament's length of that filament gets nothing from it (see the module notes).

    Raises
    ------
    MaglevError
        On arrays of the wrong shape or holding NaN or infinity.
    """
    return field_and_gradient(points, starts, ends, currents, with_gradient=False)[0]


def segment_field_gradient(points, starts, ends, currents):
    """Analytic Jacobian of the filaments' field, ``G[n, i, j] = dB_i/dx_j`` at point n.

    Parameters
    ----------
    points : array_like, shape (N, 3) or (3,)
        Observation points, m.
    starts, ends : array_like, shape (S, 3)
        Start and end of each filament, m.
    currents : float or array_like, shape (S,)
        Current in each filament, A.

    Returns
    -------
    G : ndarray, shape (N, 3, 3) or (3, 3)
        Field gradient, T/m. Away from the filaments it is traceless (div B = 0) and
        symmetric (curl B = 0). Regularized like :func:`segment_field`.

    Raises
    ------
    MaglevError
        On arrays of the wrong shape or holding NaN or infinity.
    """
    return field_and_gradient(points, starts, ends, currents, with_gradient=True)[1]
