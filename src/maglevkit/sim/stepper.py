"""The plant's integrator: classical RK4 steps of ``kernels.derivs`` with the stops applied.

One step, :func:`rk4_step`, shared by the simulator's loop (:func:`advance_runs`, many
runs at once), the replay and the real-time runner's simulated rig (:func:`advance`, one
run), so all integrate the plant with the same arithmetic. The four stages of a step go
through one call of ``derivs``, which Numba inlines (``inline="always"``, with ``force``
inlined in it): one copy of the plant's equations instead of four, and no call per stage;
the sums are formed in the same order as the textbook formula.

:func:`advance_runs` advances every run of a batch one step at a time, runs innermost over
their (m,) arrays (structure of arrays): with the force law and the amplifier mode given
as constants, the loop over runs has no branch left but the stops' selects, and LLVM
vectorizes it (4 runs per AVX2 instruction). No operation is reordered or fused (Numba
does not contract ``a * b + c`` without ``fastmath``), so a run's result is the same bit
for bit whichever lane, chunk or batch it is computed in.
"""

from __future__ import annotations

from numba import njit

from maglevkit.plant.kernels import law_derivs
from maglevkit.plant.vectors import MODE_CURRENT, PP


@njit(inline="always")
def rk4_step(law, current, pp, z, v, i, q, f, dm, h, z_lo, z_hi):
    """One RK4 step of ``h`` s under the force law ``law`` (``pp[PP.law]``), a current
    source or not (``current``), then the stops; arguments as :func:`advance`'s."""
    sz, sv, si = z, v, i  # the stage's state
    az, av, ai = 0.0, 0.0, 0.0  # the weighted sum d1 + 2 d2 + 2 d3 + d4, in that order
    for stage in range(4):
        dz, dv, di = law_derivs(law, current, pp, sz, sv, si, q, f, dm)
        if stage == 0:
            az, av, ai = dz, dv, di
        elif stage == 3:
            az, av, ai = az + dz, av + dv, ai + di
        else:
            az, av, ai = az + 2.0 * dz, av + 2.0 * dv, ai + 2.0 * di
        c = h if stage == 2 else 0.5 * h
        sz, sv, si = z + c * dz, v + c * dv, i + c * di
    z += h / 6.0 * az
    v += h / 6.0 * av
    i += h / 6.0 * ai
    if z <= z_lo:
        z = z_lo
        v = max(v, 0.0)
    elif z >= z_hi:
        z = z_hi
        v = min(v, 0.0)
    return z, v, i


@njit(cache=True, error_model="numpy")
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
        The state after the steps (non-finite once a divisor of the equations is 0).
    """
    law = pp[PP.law]
    current = pp[PP.mode] == MODE_CURRENT
    for _ in range(n):
        z, v, i = rk4_step(law, current, pp, z, v, i, q, f, dm, h, z_lo, z_hi)
    return z, v, i


@njit(inline="always")
def advance_runs(law, current, pp, z, v, i, q, f, dm, h, n, z_lo, z_hi):
    """:func:`advance` of m runs at once, in place: ``z``, ``v``, ``i``, ``q``, ``dm`` are
    (m,) arrays, ``f`` is shared; ``law`` and ``current`` as :func:`rk4_step`'s (constants
    in the caller, so that the loop over runs vectorizes)."""
    for _ in range(n):
        for k in range(z.size):
            z[k], v[k], i[k] = rk4_step(
                law, current, pp, z[k], v[k], i[k], q[k], f, dm[k], h, z_lo, z_hi
            )
