"""Linearization of the magnet's motion about an operating point (eq. 5-7)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maglevkit import validate
from maglevkit.plant.force_law import ForceLaw


@dataclass(frozen=True)
class Linearization:
    """The linear model ``d2(dz)/dt2 = a dz + b di`` about ``(z0, i0)``, eq. (6).

    Attributes
    ----------
    z0 : float
        Operating position, m.
    i0 : float
        Operating current, A (by default the equilibrium current at z0).
    K_i : float
        dF/di at (z0, i0), N/A.
    K_z : float
        dF/dz at (z0, i0), N/m.
    a : float
        K_z / m, 1/s^2.
    b : float
        K_i / m, m/(s^2 A).
    """

    z0: float
    i0: float
    K_i: float
    K_z: float
    a: float
    b: float

    @property
    def poles(self) -> np.ndarray:
        """Open-loop poles ``+-sqrt(a)``, 1/s."""
        r = np.sqrt(self.a + 0j)
        return np.array([r, -r])


def linearize(law: ForceLaw, mass: float, gravity: float, z0: float,
              i0: float | None = None) -> Linearization:
    """Linearize ``m z'' = F(z, i) - m g`` about ``z0`` m (eq. 5-6).

    Parameters
    ----------
    law : ForceLaw
    mass : float
        kg.
    gravity : float
        m/s^2.
    z0 : float
        Operating position, m.
    i0 : float, optional
        Operating current, A; default: the equilibrium current at ``z0``
        (:meth:`ForceLaw.equilibrium_current`: closed form but for a grid table). The paper
        evaluates K_z at its rounded 0.304 A, which is what reproduces its 11.5954 N/m
        and 1579.75 1/s^2 (the exact equilibrium current 0.30422 A gives 11.6038 N/m).
    """
    z0 = validate.finite("z0", z0)
    i_eq = float(law.equilibrium_current(z0, mass * gravity))
    i0 = i_eq if i0 is None else validate.finite("i0", i0)
    k_z = float(law.dforce_dz(z0, i0))
    k_i = float(law.dforce_di(z0, i0))
    return Linearization(z0=z0, i0=float(i0), K_i=k_i, K_z=k_z, a=k_z / mass, b=k_i / mass)
