"""Levitation force laws F(z, i) on the magnet, N.

The coil's field is linear in its current, so both the experimental law, eq. (3), and
the theoretical law of eq. (2) have the form ``F = i * phi(gap)`` with ``gap = h - z``.
The linear law is the linear model about a stated operating point, used to check the
simulator against python-control exactly. The power law ``F = k (i + i_c)^n / (gap +
d0)^p`` covers the common published rigs: an iron core lifting a steel ball (n = 2, p = 2),
a coil lifting a small magnet (n = 1, p = 4), a permanent magnet on the core (i_c). The
table law reads ``phi(gap)`` or ``F(gap, i)`` from a CSV file (:mod:`maglevkit.plant.tables`).

The formulas live once, in :func:`maglevkit.plant.kernels.force`; :class:`ForceLaw` is
the numpy-facing view of a packed plant vector, with the equilibrium current of each law:
in closed form for the laws affine in the current and for the power law, by root finding
on the grid table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from maglevkit.errors import MaglevError
from maglevkit.plant import vectors
from maglevkit.plant.params import Params, param
from maglevkit.plant.tables import grid_spline, load_force_table, phi_spline

#: Force-law names.
LAWS = ("experimental", "theoretical", "linear", "power", "table")

#: The laws that read eq. (3)'s coefficients (the linear law linearizes eq. 3).
_EQ3 = {"law": ("experimental", "linear")}
_POWER = {"law": ("power",)}


@dataclass(frozen=True)
class ForceModel(Params):
    """Which force law the rig uses, and its coefficients.

    Eq. (3): ``F = C i / (c0 + c1 (h - z) + c2 (h - z)^2)``, with h and z in m (the
    paper prints the coefficients for SI units; see ``NOTES.md``). Only the ratios of
    C, c0, c1, c2 matter: scaling all four by one factor leaves the law unchanged.
    Each coefficient belongs to the laws that use it; a rig file holds only those.
    """

    law: str = param("experimental", "", ("choice", LAWS),
                     "experimental = eq. (3); theoretical = eq. (2) tabulated; "
                     "linear = eq. (5) about linear_z0; power = k (i + i_c)^n / (gap + d0)^p; "
                     "table = phi(gap) or F(gap, i) from a CSV file")
    C: float = param(0.01786, "N/A", ("positive",), "numerator of eq. (3)", when=_EQ3)
    c0: float = param(0.04161, "1", ("positive",), "constant term of eq. (3)'s denominator",
                      when=_EQ3)
    c1: float = param(4.7638, "1/m", ("non_negative",), "gap term of eq. (3)'s denominator",
                      when=_EQ3)
    c2: float = param(924.5454, "1/m^2", ("non_negative",),
                      "squared-gap term of eq. (3)'s denominator", when=_EQ3)
    linear_z0: float = param(1.0e-3, "m", ("non_negative",),
                             "operating point of the linear law, linearized from eq. (3) "
                             "(sec. 3.2: z0 = 1 mm)", when={"law": ("linear",)})
    table_points: int = param(161, "", ("integer", 8, 2001),
                              "gaps in [0, h] at which the theoretical law is tabulated",
                              when={"law": ("theoretical",)})
    k: float = param(3.2654e-5, "N m^p/A^n", ("positive",),
                     "power law's constant (default: Quanser MAGLEV's Km / 2)", when=_POWER)
    n: float = param(2.0, "1", ("positive",), "power law's exponent of the current",
                     when=_POWER)
    p: float = param(2.0, "1", ("non_negative",), "power law's exponent of the gap",
                     when=_POWER)
    i_c: float = param(0.0, "A", ("finite",),
                       "power law's current offset (a permanent magnet on the core)",
                       when=_POWER)
    d0: float = param(0.0, "m", ("finite",), "power law's gap offset", when=_POWER)
    table: str = param("force.csv", "", ("path",),
                       "CSV file: gap and phi (N/A), or gap, current and force (N)",
                       when={"law": ("table",)})

    def _check(self) -> None:
        if self.law == "table":
            try:
                load_force_table(self.table)
            except MaglevError as exc:
                raise MaglevError(f"table: {exc}") from None


def experimental_vector(model: ForceModel) -> np.ndarray:
    """The law block of the plant vector for eq. (3)
    (:data:`~maglevkit.plant.vectors.EXPERIMENTAL_LAW`)."""
    return vectors.EXPERIMENTAL_LAW.pack({"C": model.C, "c0": model.c0, "c1": model.c1,
                                          "c2": model.c2})


def linear_vector(z0: float, i0: float, weight: float, k_z: float, k_i: float) -> np.ndarray:
    """The law block for the linear law (:data:`~maglevkit.plant.vectors.LINEAR_LAW`); the force
    at the operating point is ``weight``, N."""
    return vectors.LINEAR_LAW.pack({"z0": z0, "i0": i0, "F0": weight, "K_z": k_z, "K_i": k_i})


def table_vector(gaps: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """The law block for a tabulated ``phi`` (N/A) at increasing ``gaps`` (m):
    :data:`~maglevkit.plant.vectors.TABLE_LAW` and its spline
    (:func:`maglevkit.plant.tables.phi_spline`: the not-a-knot cubic spline, C2)."""
    head, data = phi_spline(np.asarray(gaps, dtype=float), np.asarray(phi, dtype=float))
    return np.concatenate([vectors.TABLE_LAW.pack(head), data])


def power_vector(model: ForceModel) -> np.ndarray:
    """The law block for the power law (:data:`~maglevkit.plant.vectors.POWER_LAW`)."""
    return vectors.POWER_LAW.pack({"k": model.k, "n": model.n, "p": model.p,
                                   "i_c": model.i_c, "d0": model.d0})


def file_table_vector(model: ForceModel) -> tuple[int, np.ndarray]:
    """The kernel's law code and law block for ``force.table``: a phi table
    (:data:`~maglevkit.plant.vectors.TABLE_LAW`) or a grid (``GRID_LAW``)."""
    table = load_force_table(model.table)
    if table.form == "phi":
        return vectors.LAW_TABLE, table_vector(table.gaps, table.values)
    head = vectors.GRID_LAW.pack({"nx": table.gaps.size, "ny": table.currents.size})
    return vectors.LAW_GRID, np.concatenate([head, grid_spline(table)])


class ForceLaw:
    """A force law as vectorized functions of position and current.

    All methods broadcast ``z`` (m) and ``i`` (A) against each other and return an array
    of the broadcast shape (a float for scalar inputs).

    Parameters
    ----------
    plant_params : ndarray
        A packed plant vector (``rig.plant_params()``); only its law part and h are used.
    name : str, optional
        The law's name in :data:`LAWS` (the kernel's code does not tell a theoretical
        table from a file's); default: from the code.
    """

    def __init__(self, plant_params: np.ndarray, name: str | None = None) -> None:
        self.params = np.ascontiguousarray(plant_params, dtype=float)
        self.code = int(self.params[vectors.PP.law])
        default = {vectors.LAW_EXPERIMENTAL: "experimental", vectors.LAW_TABLE: "table",
                   vectors.LAW_LINEAR: "linear", vectors.LAW_POWER: "power",
                   vectors.LAW_GRID: "table"}[self.code]
        self.name = default if name is None else name

    def _eval(self, z: Any, i: Any) -> tuple[np.ndarray | float, ...]:
        zb, ib = np.broadcast_arrays(np.asarray(z, dtype=float), np.asarray(i, dtype=float))
        # lazy: Numba loads on the first kernel call (a rig is built and printed without it)
        from maglevkit.plant import kernels

        out = kernels.force_many(self.params, zb.ravel().copy(), ib.ravel().copy())
        if zb.ndim == 0:
            return tuple(float(x[0]) for x in out)
        return tuple(x.reshape(zb.shape) for x in out)

    def force(self, z: Any, i: Any) -> np.ndarray | float:
        """Levitation force, N."""
        return self._eval(z, i)[0]

    def dforce_dz(self, z: Any, i: Any) -> np.ndarray | float:
        """Partial derivative of the force with respect to position, N/m."""
        return self._eval(z, i)[1]

    def dforce_di(self, z: Any, i: Any) -> np.ndarray | float:
        """Partial derivative of the force with respect to current, N/A."""
        return self._eval(z, i)[2]

    def equilibrium_current(self, z: Any, weight: float) -> np.ndarray | float:
        """The current, A, whose force at ``z`` m (any shape) balances ``weight`` N.

        - eq. (3), the phi tables and the linear law are affine in the current:
          ``i = (W - F(z, 0)) / (dF/di)``;
        - the power law in closed form: ``i = (W (gap + d0)^p / k)^(1/n) - i_c``;
        - the grid table by Brent's method on the current, between the grid's currents
          widened by their span on each side (the grid's tangent planes beyond).

        Raises
        ------
        MaglevError
            Where the law gives no lift (dF/di <= 0), or a grid holds no current that
            lifts ``weight`` at a position.
        """
        zs = np.asarray(z, dtype=float)
        if self.code == vectors.LAW_POWER:
            pp = self.params
            g = pp[vectors.PP.h] - zs + pp[vectors.POW.d0]
            w = (weight * g ** pp[vectors.POW.p] / pp[vectors.POW.k]) ** (1.0 / pp[vectors.POW.n])
            out = w - pp[vectors.POW.i_c]
        elif self.code == vectors.LAW_GRID:
            out = np.vectorize(lambda zk: self._grid_equilibrium(float(zk), weight))(zs)
        else:
            k_i = np.asarray(self.dforce_di(zs, 0.0))
            if np.any(k_i <= 0.0):
                bad = zs.flat[int(np.argmax(k_i.ravel() <= 0.0))] if zs.ndim else float(zs)
                raise MaglevError(f"z0 = {bad!r} m: the force law gives no lift there "
                                  f"(dF/di <= 0)")
            out = (weight - np.asarray(self.force(zs, 0.0))) / k_i
        return float(out) if np.ndim(out) == 0 else np.asarray(out)

    def _grid_equilibrium(self, z: float, weight: float) -> float:
        pp = self.params
        ny = int(pp[vectors.GRID.ny])
        at = vectors.GRID_DATA + int(pp[vectors.GRID.nx])
        lo, hi = pp[at], pp[at + ny - 1]
        span = hi - lo
        lo, hi = lo - span, hi + span
        excess = lambda i: self.force(z, i) - weight  # noqa: E731
        if not excess(lo) < 0.0 < excess(hi):
            raise MaglevError(f"z0 = {z!r} m: no current in [{lo:g}, {hi:g}] A of the force "
                              f"table lifts the weight {weight:g} N there")
        # lazy: SciPy loads only for a grid law's equilibrium
        from scipy.optimize import brentq

        return float(brentq(excess, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps))

    def equilibrium_slope(self, z: Any, weight: float) -> np.ndarray | float:
        """d(equilibrium current)/dz, A/m: ``-(dF/dz)/(dF/di)`` at the equilibrium (the
        implicit-function theorem); for the power law ``-(p/n) (i + i_c) / (gap + d0)``."""
        i0 = self.equilibrium_current(z, weight)
        out = -np.asarray(self.dforce_dz(z, i0)) / np.asarray(self.dforce_di(z, i0))
        return float(out) if out.ndim == 0 else out

    def __repr__(self) -> str:
        return f"ForceLaw({self.name!r})"
