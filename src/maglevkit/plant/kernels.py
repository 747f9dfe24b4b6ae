"""Compiled plant kernels: the sensor chain, the actuator chain and the equations of motion.

Every kernel is a Numba ``@njit`` function of scalars plus one packed float64 parameter
vector, so the simulator's compiled loop calls them directly. The rig builds the vectors
(:meth:`maglevkit.plant.Rig.sensor_params`, ``actuator_params``, ``plant_params``), each
declared once in :mod:`maglevkit.plant.vectors` as a :class:`~maglevkit.layout.Layout`;
the kernels index them by name through the layout's namedtuple (``sp[SP.kind]``,
``pp[EXP.C]``), which Numba folds into constants. The numpy-facing API of the rig
(``rig.measure``, ``rig.actuate``, ``rig.derivs``, the force laws) calls the same functions
through the array wrappers at the end of this module, so each formula exists once.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit

from maglevkit.plant.vectors import (
    AP,
    CURVE,
    CURVE_DATA,
    EXP,
    GRID,
    GRID_DATA,
    HALL,
    IDEAL,
    LAW_EXPERIMENTAL,
    LAW_GRID,
    LAW_LINEAR,
    LAW_POWER,
    LIN,
    MODE_CURRENT,
    POW,
    PP,
    SENSOR,
    SENSOR_CURVE,
    SENSOR_IDEAL,
    SP,
    TAB,
    TABLE_DATA,
)


# -- converters ---------------------------------------------------------------------------
@njit(cache=True, inline="always")
def code(v, lo, hi, levels):
    """The code of ``v`` V: the nearest of ``levels`` codes over [lo, hi), clipped to the span.

    The step is ``(hi - lo) / levels``; code k stands for ``lo + k * step``,
    k = 0 .. levels - 1. ``v`` must be finite.
    """
    step = (hi - lo) / levels
    k = math.floor((v - lo) / step + 0.5)
    return min(max(k, 0.0), levels - 1.0)


@njit(cache=True, inline="always")
def quantize(v, lo, hi, levels):
    """Round ``v`` V to the voltage of its code (:func:`code`)."""
    return lo + code(v, lo, hi, levels) * ((hi - lo) / levels)


# -- sensor chain -------------------------------------------------------------------------
@njit(cache=True, inline="always")
def magnet_axial_field(bscale, radius, height, d):
    """On-axis field of a uniformly magnetized cylinder at distance ``d`` m from a face, T.

    ``B = bscale * ((d + H) / sqrt((d + H)^2 + R^2) - d / sqrt(d^2 + R^2))`` with
    ``bscale = mu0 M / 2``; valid outside the magnet (d >= 0).
    """
    dh = d + height
    r2 = radius * radius
    return bscale * (dh / math.sqrt(dh * dh + r2) - d / math.sqrt(d * d + r2))


@njit(cache=True)
def sensor_voltage(sp, z, i):
    """Noise-free sensor output, V, for magnet position ``z`` m and coil current ``i`` A.

    Ideal kind: ``gain * z``. Hall kind: null + sensitivity * (magnet field at distance
    ``distance + z`` + feedthrough * i), clipped to [``v_low``, ``v_high``]. Curve kind:
    the polynomial or the spline at ``z``, + feedthrough * i, clipped.
    """
    return kind_sensor_voltage(sp[SP.kind], sp, z, i)


@njit(inline="always")
def kind_sensor_voltage(kind, sp, z, i):
    """:func:`sensor_voltage` for the sensor kind ``kind`` (``sp[SP.kind]``), given apart
    so that a loop compiled for one kind (a constant) keeps only that kind's branch."""
    if kind == SENSOR_IDEAL:
        return sp[IDEAL.gain] * z
    if kind == SENSOR_CURVE:
        if sp[CURVE.form] == 0.0:
            v = 0.0
            for k in range(int(sp[CURVE.n]) - 1, -1, -1):
                v = v * z + sp[CURVE_DATA + k]
        else:
            v, _ = spline(sp, CURVE, CURVE_DATA, z)
        v += sp[CURVE.feedthrough] * i
        return min(max(v, sp[CURVE.v_low]), sp[CURVE.v_high])
    b = magnet_axial_field(sp[HALL.bscale], sp[HALL.radius], sp[HALL.height], sp[HALL.distance] + z)
    v = sp[HALL.null] + sp[HALL.sensitivity] * (b + sp[HALL.feedthrough] * i)
    return min(max(v, sp[HALL.v_low]), sp[HALL.v_high])


@njit(cache=True)
def adc(sp, v):
    """The A/D converter: ``v`` V -> the voltage its code stands for, V."""
    return switched_adc(sp[SP.adc_on] != 0.0, sp, v)


@njit(inline="always")
def switched_adc(on, sp, v):
    """:func:`adc` quantizing (``on``) or ideal, given apart as :func:`kind_sensor_voltage`
    is."""
    return quantize(v, sp[SP.adc_lo], sp[SP.adc_hi], sp[SP.adc_levels]) if on else v


@njit(cache=True)
def adc_code(sp, v):
    """The A/D's code for ``v`` V (finite): an integer-valued float in 0 .. 2**bits - 1, or,
    for an ideal A/D, ``(v - lo) / step`` unrounded and unclipped."""
    lo = sp[SP.adc_lo]
    hi = sp[SP.adc_hi]
    levels = sp[SP.adc_levels]
    if sp[SP.adc_on] == 0.0:
        return (v - lo) / ((hi - lo) / levels)
    return code(v, lo, hi, levels)


@njit(cache=True, inline="always")
def calibrate(sp, v, u):
    """The calibration: A/D reading ``v`` V -> position, m: a cubic in Horner form of
    ``v - comp u``, ``u`` the current command the software last wrote, A."""
    x = v - sp[SP.comp] * u
    return sp[SP.cal0] + x * (sp[SP.cal1] + x * (sp[SP.cal2] + x * sp[SP.cal3]))


@njit(cache=True)
def measure(sp, z, i, noise, u):
    """Position the controller reads, m: sensor (+ ``noise`` V) -> A/D -> calibration, with
    ``u`` A the last current command (the feedthrough compensation's)."""
    return kind_measure(sp[SP.kind], sp[SP.adc_on] != 0.0, sp, z, i, noise, u)


@njit(inline="always")
def kind_measure(kind, adc_on, sp, z, i, noise, u):
    """:func:`measure` for the sensor kind ``kind`` and an A/D that quantizes or not
    (``adc_on``), given apart as :func:`kind_sensor_voltage` is."""
    return calibrate(sp, switched_adc(adc_on, sp, kind_sensor_voltage(kind, sp, z, i) + noise), u)


# -- actuator chain -----------------------------------------------------------------------
@njit(cache=True, inline="always")
def actuate(ap, u):
    """Current command ``u`` A -> D/A -> amplifier output: V (voltage mode) or A (current)."""
    v = u * ap[AP.volts_per_amp]
    if ap[AP.dac_on] != 0.0:
        v = quantize(v, ap[AP.dac_lo], ap[AP.dac_hi], ap[AP.dac_levels])
    q = ap[AP.gain] * v
    if ap[AP.saturate] != 0.0:
        q = min(max(q, ap[AP.out_min]), ap[AP.out_max])
    return q


@njit(cache=True)
def output_range(ap):
    """The lowest and highest output :func:`actuate` reaches, V or A: the D/A's end codes
    times the gain, clipped to the amplifier's limits; ``-inf``, ``inf`` without either."""
    lo, hi = -math.inf, math.inf
    if ap[AP.dac_on] != 0.0:
        span = ap[AP.dac_hi] - ap[AP.dac_lo]
        lo = ap[AP.gain] * ap[AP.dac_lo]
        hi = ap[AP.gain] * (ap[AP.dac_lo] + (ap[AP.dac_levels] - 1.0) * (span / ap[AP.dac_levels]))
    if ap[AP.saturate] != 0.0:
        lo = min(max(lo, ap[AP.out_min]), ap[AP.out_max])
        hi = min(max(hi, ap[AP.out_min]), ap[AP.out_max])
    return lo, hi


# -- splines: the tables of the force laws and of the sensor ----------------------------
@njit(cache=True)
def hermite(p0, p1, m0, m1, s):
    """The cubic Hermite basis on one interval: value and d/ds at ``s`` in [0, 1].

    ``p0``, ``p1`` are the end values and ``m0``, ``m1`` the end slopes times the width.
    """
    s2 = s * s
    s3 = s2 * s
    value = ((2.0 * s3 - 3.0 * s2 + 1.0) * p0 + (s3 - 2.0 * s2 + s) * m0
             + (-2.0 * s3 + 3.0 * s2) * p1 + (s3 - s2) * m1)
    slope = ((6.0 * s2 - 6.0 * s) * p0 + (3.0 * s2 - 4.0 * s + 1.0) * m0
             + (-6.0 * s2 + 6.0 * s) * p1 + (3.0 * s2 - 2.0 * s) * m1)
    return value, slope


@njit(cache=True)
def cell(x, knots, at, n, uniform):
    """The interval of ``n`` increasing knots ``x[at:at + n]`` that holds ``x``: its index k
    in 0 .. n - 2 (the first or the last beyond the ends). One step when ``uniform``."""
    if uniform:
        k = int((x - knots[at]) / (knots[at + 1] - knots[at]))  # data index: knot spacing
        return min(max(k, 0), n - 2)
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if x < knots[at + mid]:
            hi = mid
        else:
            lo = mid
    return lo


@njit(cache=True)
def spline(vec, head, knots, x):
    """A cubic spline stored in ``vec``: value and slope at ``x``.

    ``head`` is the index tuple of the block that declares it (:data:`TAB`, :data:`CURVE`):
    ``vec[head.n]`` knots, ``vec[head.uniform]`` 1 when equally spaced; from index
    ``knots`` on, ``n`` knots, ``n`` values and ``n`` slopes. Between knots the cubic
    Hermite through the values and slopes (the not-a-knot spline itself when the slopes
    are its own), beyond the ends the line along the end slope.
    """
    n = int(vec[head.n])
    vals = knots + n
    slopes = vals + n
    if x <= vec[knots]:
        return vec[vals] + vec[slopes] * (x - vec[knots]), vec[slopes]
    if x >= vec[knots + n - 1]:
        last = n - 1
        return (vec[vals + last] + vec[slopes + last] * (x - vec[knots + last]),
                vec[slopes + last])
    k = cell(x, vec, knots, n, vec[head.uniform] != 0.0)
    width = vec[knots + k + 1] - vec[knots + k]
    value, slope = hermite(vec[vals + k], vec[vals + k + 1], vec[slopes + k] * width,
                           vec[slopes + k + 1] * width, (x - vec[knots + k]) / width)
    return value, slope / width


@njit(cache=True)
def grid(pp, x, y):
    """The grid law's bicubic F(x = gap, y = current): F, dF/dx, dF/dy.

    On each cell the bicubic Hermite through F, F_x, F_y and F_xy at its four corners (the
    tensor-product spline when those are its own); beyond the grid, the tangent plane at
    the nearest point of the grid.
    """
    nx = int(pp[GRID.nx])
    ny = int(pp[GRID.ny])
    xs = GRID_DATA
    ys = xs + nx
    nodes = nx * ny
    f0 = ys + ny
    cx = min(max(x, pp[xs]), pp[xs + nx - 1])
    cy = min(max(y, pp[ys]), pp[ys + ny - 1])
    a = cell(cx, pp, xs, nx, False)
    b = cell(cy, pp, ys, ny, False)
    wx = pp[xs + a + 1] - pp[xs + a]
    wy = pp[ys + b + 1] - pp[ys + b]
    s = (cx - pp[xs + a]) / wx
    t = (cy - pp[ys + b]) / wy
    # Basis values and derivatives: [h00, h01, h10, h11] for each axis.
    s2 = s * s
    s3 = s2 * s
    t2 = t * t
    t3 = t2 * t
    hx = (2.0 * s3 - 3.0 * s2 + 1.0, -2.0 * s3 + 3.0 * s2, (s3 - 2.0 * s2 + s) * wx,
          (s3 - s2) * wx)
    dhx = ((6.0 * s2 - 6.0 * s) / wx, (-6.0 * s2 + 6.0 * s) / wx, 3.0 * s2 - 4.0 * s + 1.0,
           3.0 * s2 - 2.0 * s)
    hy = (2.0 * t3 - 3.0 * t2 + 1.0, -2.0 * t3 + 3.0 * t2, (t3 - 2.0 * t2 + t) * wy,
          (t3 - t2) * wy)
    dhy = ((6.0 * t2 - 6.0 * t) / wy, (-6.0 * t2 + 6.0 * t) / wy, 3.0 * t2 - 4.0 * t + 1.0,
           3.0 * t2 - 2.0 * t)
    f = 0.0
    fx = 0.0
    fy = 0.0
    for i in range(2):
        for j in range(2):
            node = (a + i) * ny + (b + j)
            v = pp[f0 + node]
            vx = pp[f0 + nodes + node]
            vy = pp[f0 + 2 * nodes + node]
            vxy = pp[f0 + 3 * nodes + node]
            f += (hx[i] * hy[j] * v + hx[2 + i] * hy[j] * vx + hx[i] * hy[2 + j] * vy
                  + hx[2 + i] * hy[2 + j] * vxy)
            fx += (dhx[i] * hy[j] * v + dhx[2 + i] * hy[j] * vx + dhx[i] * hy[2 + j] * vy
                   + dhx[2 + i] * hy[2 + j] * vxy)
            fy += (hx[i] * dhy[j] * v + hx[2 + i] * dhy[j] * vx + hx[i] * dhy[2 + j] * vy
                   + hx[2 + i] * dhy[2 + j] * vxy)
    return f + fx * (x - cx) + fy * (y - cy), fx, fy


# -- force laws ---------------------------------------------------------------------------
@njit(cache=True, inline="always")
def force(pp, z, i):
    """Levitation force and its partials at position ``z`` m, current ``i`` A.

    Returns
    -------
    (F, dF_dz, dF_di) : tuple of float
        N, N/m and N/A. For the experimental and table laws F = i phi(h - z); for the
        power law F = k sgn(w) |w|^n / (gap + d0)^p with w = i + i_c (odd in w: the sign
        of a magnet's force; a steel ball's amplifier is unipolar, so w >= 0 there).
    """
    return law_force(pp[PP.law], pp, z, i)


@njit(inline="always")
def law_force(law, pp, z, i):
    """:func:`force` for the force law ``law`` (``pp[PP.law]``), given apart so that a loop
    compiled for one law (a constant) keeps only that law's branch."""
    if law == LAW_LINEAR:
        f = pp[LIN.F0] + pp[LIN.K_z] * (z - pp[LIN.z0]) + pp[LIN.K_i] * (i - pp[LIN.i0])
        return f, pp[LIN.K_z], pp[LIN.K_i]
    gap = pp[PP.h] - z
    if law == LAW_POWER:
        w = i + pp[POW.i_c]
        g = gap + pp[POW.d0]
        n = pp[POW.n]
        scale = pp[POW.k] / g ** pp[POW.p]
        mag = abs(w) ** (n - 1.0)
        f = scale * w * mag
        return f, pp[POW.p] * f / g, scale * n * mag
    if law == LAW_GRID:
        f, f_gap, f_i = grid(pp, gap, i)
        return f, -f_gap, f_i
    if law == LAW_EXPERIMENTAL:
        den = pp[EXP.c0] + pp[EXP.c1] * gap + pp[EXP.c2] * gap * gap
        phi = pp[EXP.C] / den
        dphi = -pp[EXP.C] * (pp[EXP.c1] + 2.0 * pp[EXP.c2] * gap) / (den * den)
    else:
        phi, dphi = spline(pp, TAB, TABLE_DATA, gap)
    return i * phi, -i * dphi, phi


@njit(cache=True, inline="always")
def derivs(pp, z, v, i, q, f_ext, dm):
    """State derivatives of the magnet and the coil.

    ``(m + dm) z'' = F(z, i) - (m + dm) g + f_ext``. A voltage-driven coil (voltage or PWM
    amplifier) obeys ``d(L(gap) i)/dt = q - R i - e`` with ``L(gap) = L + L_gap a / (a +
    gap)`` and the motional EMF ``e = back_emf dF/di dz/dt``:
    ``L(gap) di/dt = q - R i - (i dL/dz + back_emf dF/di) dz/dt``. A current source with a
    time constant ``tau`` follows its output, ``tau di/dt = q - i``; with ``tau = 0``,
    ``di/dt = 0`` and the engine sets ``i = q`` at each sample.

    Parameters
    ----------
    pp : ndarray
        ``rig.plant_params()``.
    z, v, i : float
        Position m, velocity m/s, coil current A.
    q : float
        Amplifier output: V (voltage and PWM modes) or A (current mode).
    f_ext : float
        External force on the magnet, N, upward positive.
    dm : float
        Added mass, kg.

    Returns
    -------
    (dz, dv, di) : tuple of float
        m/s, m/s^2, A/s.
    """
    return law_derivs(pp[PP.law], pp[PP.mode] == MODE_CURRENT, pp, z, v, i, q, f_ext, dm)


@njit(inline="always")
def law_derivs(law, current, pp, z, v, i, q, f_ext, dm):
    """:func:`derivs` for the force law ``law`` and a current source or not (``current``),
    given apart so that a loop compiled for one law and mode (constants) keeps only their
    branches."""
    m = pp[PP.mass] + dm
    f, _, f_i = law_force(law, pp, z, i)
    dv = (f + f_ext) / m - pp[PP.g]
    if current:
        tau = pp[PP.current_tau]
        di = (q - i) / tau if tau > 0.0 else 0.0
        return v, dv, di
    a = pp[PP.L_length]
    gap = pp[PP.h] - z
    added = pp[PP.L_gap] * a / (a + gap)
    dl_dz = added / (a + gap)
    emf = (i * dl_dz + pp[PP.back_emf] * f_i) * v
    di = (q - pp[PP.R] * i - emf) / (pp[PP.L] + added)
    return v, dv, di


# -- array wrappers for the numpy-facing API (1-D float64 arrays of equal length) ---------
# Each compiles, on first use, for the sensor kind and A/D, or the force law and mode, of
# the vector it is given (:func:`_for_vector`): a rig with the paper's law never compiles
# the spline or grid laws' code.
_COPIES: dict = {}


def _for_vector(fn, **constants):
    """``fn``'s code compiled with the module globals ``constants`` (names to ints or bools)
    as constants, cached on disk under a name that carries them."""
    key = (fn, tuple(sorted(constants.items())))
    if key not in _COPIES:
        suffix = "_".join(f"{name}{int(value)}" for name, value in sorted(constants.items()))
        name = f"{fn.__name__}_{suffix}"
        copy = types.FunctionType(fn.__code__, {**fn.__globals__, **constants}, name)
        copy.__qualname__ = name
        _COPIES[key] = njit(cache=True)(copy)
    return _COPIES[key]


def _sensor_constants(sp):
    return {"SENSOR": int(sp[SP.kind]), "ADC": bool(sp[SP.adc_on] != 0.0)}


def _plant_constants(pp):
    return {"LAW": int(pp[PP.law]), "CURRENT": bool(pp[PP.mode] == MODE_CURRENT)}


def _sensor_voltage_many(sp, z, i):
    out = np.empty(z.size)
    for k in range(z.size):
        out[k] = kind_sensor_voltage(SENSOR, sp, z[k], i[k])  # noqa: F821 (_for_vector)
    return out


def sensor_voltage_many(sp, z, i):
    """:func:`sensor_voltage` over arrays, V."""
    return _for_vector(_sensor_voltage_many, **_sensor_constants(sp))(sp, z, i)


def _measure_many(sp, z, i, noise, u):
    out = np.empty(z.size)
    for k in range(z.size):
        out[k] = kind_measure(SENSOR, ADC, sp, z[k], i[k], noise[k], u[k])  # noqa: F821
    return out


def measure_many(sp, z, i, noise, u):
    """:func:`measure` over arrays, m."""
    return _for_vector(_measure_many, **_sensor_constants(sp))(sp, z, i, noise, u)


@njit(cache=True)
def actuate_many(ap, u):
    """:func:`actuate` over an array."""
    out = np.empty(u.size)
    for k in range(u.size):
        out[k] = actuate(ap, u[k])
    return out


def _force_many(pp, z, i):
    out = np.empty((3, z.size))
    for k in range(z.size):
        out[0, k], out[1, k], out[2, k] = law_force(LAW, pp, z[k], i[k])  # noqa: F821
    return out


def force_many(pp, z, i):
    """:func:`force` over arrays: an (3, N) array of F N, dF/dz N/m, dF/di N/A."""
    return _for_vector(_force_many, **_plant_constants(pp))(pp, z, i)


def _derivs_many(pp, z, v, i, q, f_ext, dm):
    out = np.empty((3, z.size))
    for k in range(z.size):
        out[0, k], out[1, k], out[2, k] = law_derivs(
            LAW, CURRENT, pp, z[k], v[k], i[k], q[k], f_ext[k], dm[k]  # noqa: F821
        )
    return out


def derivs_many(pp, z, v, i, q, f_ext, dm):
    """:func:`derivs` over arrays: an (3, N) array of dz, dv, di."""
    return _for_vector(_derivs_many, **_plant_constants(pp))(pp, z, v, i, q, f_ext, dm)
