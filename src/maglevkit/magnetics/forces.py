"""Force and torque on the magnet's dipole cloud in the coil's field (eq. 2).

For dipoles ``m_k`` at ``r_k`` around the magnet's centre ``c``:

``F = sum_k (m_k . grad) B(r_k)``, i.e. ``F_i = sum_k G_ij(r_k) m_kj`` (eq. 2), and

``T = sum_k m_k x B(r_k) + (r_k - c) x F_k``, the torque about the centre on the magnet
as one rigid body: the dipoles' own torques plus the moments of their forces (the second
term vanishes in a uniform gradient; Magpylib's ``getFT`` uses the same definition with
``pivot="centroid"``).

Both fields are linear in the coil's current, so on the axis ``F_z = i phi(gap)``;
:func:`axial_force_per_amp` gives ``phi``.
"""

from __future__ import annotations

import numpy as np

from maglevkit import validate
from maglevkit.errors import MaglevError
from maglevkit.magnetics.coils import SquareSolenoid
from maglevkit.magnetics.magnets import CylinderMagnet
from maglevkit.magnetics.segments import field_and_gradient

#: Field points evaluated per kernel call (bounds the memory to about 25 MB of B and G).
MAX_POINTS = 1 << 18


def magnet_force(coil, magnet: CylinderMagnet, centres, current: float):
    """Force and torque on ``magnet`` centred at ``centres`` in the field of ``coil``.

    Parameters
    ----------
    coil : SquareSolenoid
        Or any object with ``field_and_gradient(points, current) -> (B, G)``.
    magnet : CylinderMagnet
        The magnet; its dipole cloud is placed around each centre.
    centres : array_like, shape (N, 3) or (3,)
        Positions of the magnet's centre, m.
    current : float
        Coil current, A.

    Returns
    -------
    F, T : ndarray, each shape (N, 3) or (3,)
        Force on the magnet, N, and torque about its centre, N m.
    """
    centres, single = validate.points("centres", centres)
    offsets, moments = magnet.cloud()
    force, torque = np.empty_like(centres), np.empty_like(centres)
    for part in _chunks(centres.shape[0], offsets.shape[0]):
        points = (centres[part, None, :] + offsets[None, :, :]).reshape(-1, 3)
        b, g = coil.field_and_gradient(points, current)
        shape = (points.shape[0] // offsets.shape[0], offsets.shape[0], 3)
        b = b.reshape(shape)
        f_k = np.einsum("nkij,kj->nki", g.reshape(shape + (3,)), moments)
        force[part] = f_k.sum(axis=1)
        torque[part] = (np.cross(moments[None], b) + np.cross(offsets[None], f_k)).sum(axis=1)
    if single:
        return force[0], torque[0]
    return force, torque


def _chunks(n_centres: int, n_cloud: int) -> list[slice]:
    """Slices of the centres so that each holds at most ``MAX_POINTS`` cloud points."""
    step = max(1, MAX_POINTS // n_cloud)
    return [slice(k, k + step) for k in range(0, n_centres, step)]


def centres_on_axis(coil, magnet: CylinderMagnet, gaps) -> np.ndarray:
    """Centres (G, 3), m, of ``magnet`` on the z axis below ``coil`` at the given gaps.

    The gap is the distance from the magnet's top (its highest point) down from the
    coil's bottom face ``z = -coil.height / 2``: the centre is at
    ``z = -coil.height/2 - gap - magnet.half_extent_z``.

    Parameters
    ----------
    gaps : array_like, shape (G,) or float
        Gaps, m, each >= 0.
    """
    gaps = np.atleast_1d(validate.finite_array("gaps", gaps))
    if gaps.ndim != 1:
        raise MaglevError(f"gaps must have shape (G,); got shape {gaps.shape}")
    if np.any(gaps < 0):
        raise MaglevError(f"gaps must be >= 0 m (magnet below the coil); got min {gaps.min():g}")
    centres = np.zeros((gaps.size, 3))
    centres[:, 2] = -0.5 * coil.height - gaps - magnet.half_extent_z
    return centres


def axial_force_per_amp(coil, magnet: CylinderMagnet, gaps) -> np.ndarray:
    """Vertical force per ampere on the magnet on the axis, ``phi(gap)``, N/A.

    Since B is linear in the current, ``F_z(gap, i) = i * phi(gap)`` exactly (the
    magnet is rigid and its moment fixed). The value is
    ``magnet_force(coil, magnet, centres_on_axis(coil, magnet, gaps), 1.0)[0][:, 2]``.

    For a :class:`SquareSolenoid` and a magnet whose axis is +z or -z, it is computed
    four times faster from one side of each turn: the coil and the dipole cloud are both
    unchanged by a quarter turn about the axis, and ``dB_z/dz`` is unchanged by it, so
    each side contributes the same ``sum_k m_k dB_z/dz``. About 0.1 s for 161 gaps at the
    default resolution on one core.

    Parameters
    ----------
    coil : SquareSolenoid
        Or any coil :func:`magnet_force` accepts.
    magnet : CylinderMagnet
    gaps : array_like, shape (G,)
        Distance from the magnet's top to the coil's bottom face, m, each >= 0.

    Returns
    -------
    phi : ndarray, shape (G,)
        N/A; positive lifts the magnet.
    """
    centres = centres_on_axis(coil, magnet, gaps)
    if not (isinstance(coil, SquareSolenoid) and magnet.axis[:2] == (0.0, 0.0)):
        return magnet_force(coil, magnet, centres, 1.0)[0][:, 2]
    offsets, moments = magnet.cloud()
    starts, ends = coil.segments()
    phi = np.empty(centres.shape[0])
    for part in _chunks(centres.shape[0], offsets.shape[0]):
        points = (centres[part, None, :] + offsets[None, :, :]).reshape(-1, 3)
        _, g = field_and_gradient(points, starts[::4], ends[::4], 1.0)
        phi[part] = 4.0 * g[:, 2, 2].reshape(-1, offsets.shape[0]) @ moments[:, 2]
    return phi
