"""A control law as one affine map in its exported state coordinates, with a limited output.

The paper's five laws are affine in their state and inputs once the command limits are
lifted (:func:`maglevkit.control.design.controller_statespace`): one sample is

    s' = A s + B [y, r] + s0,    u = limit(C s + D [y, r] + u0),

and a TDC law keeps the limited command as a state (``u_prev``): its row of ``A, B, s0`` is
the output row, and the kernel stores the limited value. :func:`affine_law` reads that map
off the Numba kernel (the single source of truth), in the coordinates of the exported
state struct (:mod:`maglevkit.export.laws`), and checks that the kernel's other state
columns never reach it; ``mc_reset`` is read off the same way, as an affine map of ``y0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from maglevkit.control.design import controller_statespace
from maglevkit.errors import MaglevError
from maglevkit.export.laws import law_of

#: The laws an affine export covers (the paper's five): affine with the limits lifted, and
#: their own state dynamics stable, so every state's range follows from the inputs'.
AFFINE_LAWS = ("pd", "mpd", "tdc", "tdc-obs-rate", "tdc-fd")


@dataclass(frozen=True)
class AffineLaw:
    """One sample of a law as an affine map (module docstring).

    Attributes
    ----------
    names : tuple of str
        The exported state members, in struct order (n,).
    units : tuple of str
        Their SI units.
    A : numpy.ndarray (n, n)
    B : numpy.ndarray (n, 2)
        Columns ``y``, ``r`` (m).
    s0 : numpy.ndarray (n,)
    C : numpy.ndarray (n,)
    D : numpy.ndarray (2,)
    u0 : float
        A, the command at zero state and input.
    feedback : str or None
        The member that stores the limited command (TDC's ``u_prev``).
    reset_gain, reset_offset : numpy.ndarray (n,)
        ``mc_reset``: the state is ``reset_offset + reset_gain * y0``.
    u_min, u_max : float
        A, the command limits.
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    A: np.ndarray
    B: np.ndarray
    s0: np.ndarray
    C: np.ndarray
    D: np.ndarray
    u0: float
    feedback: str | None
    reset_gain: np.ndarray
    reset_offset: np.ndarray
    u_min: float
    u_max: float


def _base(controller: Any) -> tuple[np.ndarray, float]:
    """The kernel's next state and command at zero state and input, limits lifted."""
    p = controller.params[0].copy()
    lo, hi = controller.limit_columns
    p[lo], p[hi] = -math.inf, math.inf
    s = np.zeros(len(controller.state_names))
    u = type(controller).kernel(p, s, 0.0, 0.0)
    return s, float(u)


def _reset(controller: Any, keep: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """``mc_reset`` as ``offset + gain * y0`` on the members ``keep``, checked affine."""
    states = []
    for y0 in (0.0, 1.0, 2.0):
        c = controller.copy()
        c.reset(1, y0)
        states.append(c.state[0, keep])
    offset, gain = states[0], states[1] - states[0]
    if not np.allclose(states[2], offset + 2.0 * gain, rtol=1e-12, atol=1e-15):
        raise MaglevError(f"{controller.name}'s reset is not affine in y0: no fixed-point form")
    return gain, offset


def affine_law(controller: Any) -> AffineLaw:
    """The affine map of one designed controller (one parameter set).

    Raises
    ------
    MaglevError
        For a law outside :data:`AFFINE_LAWS`, or when a kernel state outside the exported
        struct reaches it.
    """
    if controller.name not in AFFINE_LAWS:
        raise MaglevError(
            "precision fixed needs an affine law with stable state dynamics: controller "
            f"must be one of {', '.join(AFFINE_LAWS)}; got {controller.name!r}"
        )
    claw = law_of(controller)
    if controller.params.shape[0] != 1:
        raise MaglevError(
            f"controller must hold one parameter set to export; it holds "
            f"{controller.params.shape[0]}"
        )
    ss = controller_statespace(controller)
    s_base, u_base = _base(controller)
    all_names = list(controller.state_names)
    keep = [all_names.index(f.name) for f in claw.fields]
    rest = [k for k in range(len(all_names)) if k not in keep]
    A, B, C, D = (np.asarray(m, dtype=float) for m in (ss.A, ss.B, ss.C, ss.D))
    if rest and (np.any(A[np.ix_(keep, rest)]) or np.any(C[0, rest])):
        raise MaglevError(f"{controller.name}: a state outside the exported struct reaches it")
    a, b, s0 = A[np.ix_(keep, keep)], B[keep], s_base[keep]
    c, d = C[0, keep], D[0]
    feedback = None
    for i in range(len(keep)):
        if np.array_equal(a[i], c) and np.array_equal(b[i], d) and s0[i] == u_base:
            feedback = claw.fields[i].name
    gain, offset = _reset(controller, keep)
    lo, hi = controller.limit_columns
    return AffineLaw(
        names=tuple(f.name for f in claw.fields),
        units=tuple(f.unit for f in claw.fields),
        A=a,
        B=b,
        s0=s0,
        C=c,
        D=d,
        u0=u_base,
        feedback=feedback,
        reset_gain=gain,
        reset_offset=offset,
        u_min=float(controller.params[0, lo]),
        u_max=float(controller.params[0, hi]),
    )
