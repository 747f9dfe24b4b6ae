"""The permanent magnet of section 2: a uniformly magnetized cylinder as a cloud of dipoles.

The paper models the magnet as "a collection of dipole moments" with uniform
magnetization. Here the cylinder is cut into cells that tile it exactly, and each cell
carries the moment ``M * (its volume)`` at its centroid, so the cloud's total moment is
the magnet's at any resolution; the force it gives is the midpoint-rule quadrature of
``integral (M . grad) B dV``, which converges as the square of the cell size.

Cells, for ``resolution = n``: ``n`` rings of equal radial width ``R/n``; ring 0 is one
disk-shaped cell, ring ``k >= 1`` is cut into ``4 ceil(3k/2)`` equal sectors (cells about
as wide as they are deep, and a cloud with the square coil's four-fold symmetry about
the magnet's axis); ``max(1, round(n H / R))`` slices of equal thickness along the axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from maglevkit import validate
from maglevkit.errors import MaglevError

#: Permeability of free space, N/A^2 (the paper's 4 pi 1e-7, section 2).
MU0 = 4e-7 * math.pi

#: Largest allowed cloud resolution (about 3 * 64^3 = 800 000 cells for a squat cylinder).
MAX_RESOLUTION = 64


def _rotation_from_z(axis: np.ndarray) -> np.ndarray:
    """The rotation matrix (3, 3) that takes +z to the unit vector ``axis``."""
    c = axis[2]
    if c < -1.0 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])
    v = np.array([-axis[1], axis[0], 0.0])
    vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def _unit_axis(axis) -> tuple[float, float, float]:
    arr = validate.finite_array("axis", axis, (3,))
    norm = float(np.linalg.norm(arr))
    if norm == 0.0:
        raise MaglevError(f"axis must be a non-zero vector (3,); got {tuple(arr.tolist())}")
    return tuple(float(x) for x in arr / norm)


@dataclass(frozen=True)
class CylinderMagnet:
    """An axially, uniformly magnetized cylinder, as a cloud of point dipoles.

    Parameters
    ----------
    diameter : float
        Diameter, m (paper: 10e-3).
    height : float
        Height along the axis, m (paper: 5e-3).
    moment : float
        Total dipole moment, A m^2, > 0 (paper: 0.2243). Use :meth:`from_br` to give
        the remanence instead.
    axis : array_like, shape (3,)
        Direction of the cylinder's axis and of its moment (normalized). Default +z.
    resolution : int
        Number of rings of the dipole cloud, 1 to ``MAX_RESOLUTION`` (see the module).
    """

    diameter: float = 10e-3
    height: float = 5e-3
    moment: float = 0.2243
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    resolution: int = 4

    def __post_init__(self) -> None:
        for name, value in (
            ("diameter", validate.positive("diameter", self.diameter)),
            ("height", validate.positive("height", self.height)),
            ("moment", validate.positive("moment", self.moment)),
            ("axis", _unit_axis(self.axis)),
            ("resolution", self._resolution(self.resolution)),
        ):
            object.__setattr__(self, name, value)

    @staticmethod
    def _resolution(value) -> int:
        n = validate.integer("resolution", value, minimum=1)
        if n > MAX_RESOLUTION:
            raise MaglevError(
                f"resolution must be a whole number from 1 to {MAX_RESOLUTION}; got {value!r}"
            )
        return n

    @classmethod
    def from_br(cls, diameter: float, height: float, br: float, **kwargs) -> CylinderMagnet:
        """A magnet whose moment is ``Br V / mu0`` for remanence ``br`` T (> 0)."""
        br = validate.positive("br", br)
        d = validate.positive("diameter", diameter)
        h = validate.positive("height", height)
        return cls(diameter=d, height=h, moment=br * math.pi * d * d * h / 4.0 / MU0, **kwargs)

    @classmethod
    def paper(cls, source: str = "stated", **kwargs) -> CylinderMagnet:
        """The paper's NdFeB magnet, 10 mm x 5 mm (diameter x height).

        Parameters
        ----------
        source : {"stated", "br"}
            ``"stated"``: the moment the paper states, 0.2243 A m^2 (the default, used
            for its force figures). ``"br"``: the moment from its remanence 0.321 T,
            ``Br V / mu0``, about 0.100 A m^2. The two disagree (paper/NOTES.md).
        **kwargs
            Other fields (``axis``, ``resolution``).
        """
        validate.one_of("source", source, ("stated", "br"))
        if source == "br":
            return cls.from_br(10e-3, 5e-3, 0.321, **kwargs)
        return cls(diameter=10e-3, height=5e-3, moment=0.2243, **kwargs)

    @property
    def radius(self) -> float:
        """Radius, m."""
        return 0.5 * self.diameter

    @property
    def volume(self) -> float:
        """Volume, m^3."""
        return math.pi * self.radius**2 * self.height

    @property
    def magnetization(self) -> float:
        """Magnetization ``M = m / V``, A/m."""
        return self.moment / self.volume

    @property
    def br(self) -> float:
        """Remanence equivalent to the moment, ``mu0 M``, T."""
        return MU0 * self.magnetization

    @property
    def moment_vector(self) -> np.ndarray:
        """Total moment, A m^2, shape (3,)."""
        return self.moment * np.asarray(self.axis)

    @property
    def half_extent_z(self) -> float:
        """Half the magnet's extent along z, m: from its centre to its top."""
        az = abs(self.axis[2])
        return 0.5 * self.height * az + self.radius * math.sqrt(max(0.0, 1.0 - az * az))

    @cached_property
    def _cloud(self) -> tuple[np.ndarray, np.ndarray]:
        n = self.resolution
        dr = self.radius / n
        n_z = max(1, round(n * self.height / self.radius))
        dz = self.height / n_z
        xy, area = [np.zeros((1, 2))], [math.pi * dr * dr]
        for k in range(1, n):
            sectors = 4 * math.ceil(1.5 * k)
            width = 2.0 * math.pi / sectors
            r_in, r_out = k * dr, (k + 1) * dr
            r_c = (2.0 / 3.0) * (r_out**3 - r_in**3) / (r_out**2 - r_in**2)
            r_c *= math.sin(width / 2) / (width / 2)
            theta = (np.arange(sectors) + 0.5) * width
            xy.append(r_c * np.column_stack([np.cos(theta), np.sin(theta)]))
            area.append(np.full(sectors, 0.5 * width * (r_out**2 - r_in**2)))
        xy = np.concatenate(xy)
        area = np.concatenate([np.atleast_1d(a) for a in area])
        z = -0.5 * self.height + (np.arange(n_z) + 0.5) * dz
        local = np.column_stack([np.tile(xy, (n_z, 1)), np.repeat(z, xy.shape[0])])
        rot = _rotation_from_z(np.asarray(self.axis))
        offsets = local @ rot.T
        weights = np.tile(area, n_z) * dz * self.magnetization
        moments = weights[:, None] * np.asarray(self.axis)[None, :]
        offsets.flags.writeable = False
        moments.flags.writeable = False
        return offsets, moments

    def cloud(self) -> tuple[np.ndarray, np.ndarray]:
        """The dipole cloud: ``(offsets, moments)``, each (K, 3), read-only.

        ``offsets`` are the dipoles' positions relative to the magnet's centre, m;
        ``moments`` their moments, A m^2, which sum to :attr:`moment_vector`.
        """
        return self._cloud
