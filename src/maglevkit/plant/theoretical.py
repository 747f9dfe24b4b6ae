"""The theoretical force law, eq. (2), tabulated from the magnetics.

The coil's field is linear in its current, so on the axis ``F_z = i * phi(gap)``; this
module computes ``phi`` on a grid of gaps with
:func:`maglevkit.magnetics.forces.axial_force_per_amp` for the paper's winding and the
rig's magnet. The table is cached per (magnet, h, points): it takes about a second.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np


@lru_cache(maxsize=8)
def phi_table(magnet: Any, h: float, points: int) -> tuple[np.ndarray, np.ndarray]:
    """Force per ampere ``phi`` (N/A) at ``points`` equally spaced gaps in [0, h] m.

    Parameters
    ----------
    magnet : maglevkit.plant.rig.Magnet
        Moment, radius and height of the magnet (hashable: the cache key).
    h : float
        Largest gap, m (the gap at rest).
    points : int
        Number of gaps.

    Returns
    -------
    gaps, phi : ndarray, each shape (points,)
        m and N/A; read-only.
    """
    # lazy: the magnetics (Numba) load only when the table is computed
    from maglevkit.magnetics.coils import SquareSolenoid
    from maglevkit.magnetics.forces import axial_force_per_amp
    from maglevkit.magnetics.magnets import CylinderMagnet

    cylinder = CylinderMagnet(diameter=2.0 * magnet.radius, height=magnet.height,
                              moment=magnet.moment)
    gaps = np.linspace(0.0, h, points)
    phi = axial_force_per_amp(SquareSolenoid.paper(), cylinder, gaps)
    gaps.setflags(write=False)
    phi.setflags(write=False)
    return gaps, phi
