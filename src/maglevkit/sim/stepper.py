"""The plant's integrator: classical RK4 steps of ``kernels.derivs`` with the stops applied.

One compiled function, shared by the simulator's loop and the real-time runner's
simulated rig, so both integrate the plant with the same arithmetic.
"""

from __future__ import annotations

from numba import njit

from maglevkit.plant.kernels import derivs


@njit(cache=True)
def advance(pp, z, v, i, q, f, dm, h, n, z_lo, z_hi):
    """``n`` RK4 steps of ``h`` s with the amplifier output ``q`` held.

    Parameters
    ----------
    pp : ndarray (n_p,)
        ``rig.plant_params()``.
    z, v, i : float
        Position m, velocity m/s, coil current A.
    q : float
        Amplifier output, V (voltage mode) or A (current mode).
    f, dm : float
        External force N and added mass kg, held over the steps.
    h : float
        Step, s.
    n : int
        Number of steps.
    z_lo, z_hi : float
        The stops, m. After each step ``z`` is clamped to them and a velocity into a stop
        is zeroed (the magnet rests on the support or against the solenoid).

    Returns
    -------
    (z, v, i) : tuple of float
        The state after the steps.
    """
    for _ in range(n):
        d1z, d1v, d1i = derivs(pp, z, v, i, q, f, dm)
        d2z, d2v, d2i = derivs(
            pp, z + 0.5 * h * d1z, v + 0.5 * h * d1v, i + 0.5 * h * d1i, q, f, dm
        )
        d3z, d3v, d3i = derivs(
            pp, z + 0.5 * h * d2z, v + 0.5 * h * d2v, i + 0.5 * h * d2i, q, f, dm
        )
        d4z, d4v, d4i = derivs(pp, z + h * d3z, v + h * d3v, i + h * d3i, q, f, dm)
        z += h / 6.0 * (d1z + 2.0 * d2z + 2.0 * d3z + d4z)
        v += h / 6.0 * (d1v + 2.0 * d2v + 2.0 * d3v + d4v)
        i += h / 6.0 * (d1i + 2.0 * d2i + 2.0 * d3i + d4i)
        if z <= z_lo:
            z = z_lo
            v = max(v, 0.0)
        elif z >= z_hi:
            z = z_hi
            v = min(v, 0.0)
    return z, v, i
