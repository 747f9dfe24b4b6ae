"""Derived bounds on what a fixed-point export's rounding does, from its per-update errors.

Each update of a fixed-point export errs by at most :meth:`FixedLaw.update_errors` in the
command and in each state member, against the double map applied to the same state. To
first order those errors are inputs to a linear system, and the l1 norm of a pulse
response is the exact worst-case gain from a bounded input sequence to an output (peak to
peak):

* :func:`command_bound`: the command against the double law fed the same readings, over
  ``steps`` updates in open loop, while the command stays within its limits (the law's
  own dynamics; TDC's stored command sums its errors, so this grows with ``steps``);
* :func:`position_bound`: the position in closed loop with the rig's linearized plant,
  ``|z_fixed - z_double|``; a factor 2 covers the plant's nonlinearity (``K_i`` varies
  by about 20 % over 1-2 mm) and the second-order terms.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from maglevkit.control.design import controller_statespace, sampled_plant
from maglevkit.errors import MaglevError
from maglevkit.export.fixed import FixedLaw

#: The closed loop's pulse responses are summed over this long, s (they have decayed).
L1_HORIZON = 5.0


def command_bound(plan: FixedLaw, steps: int) -> float:
    """The bound on |u_fixed - u_double| after ``steps`` updates on the same readings, A,
    while no command is limited."""
    law = plan.law
    e_u, e_s = plan.update_errors()
    e = np.array([e_s[n] for n in law.names])
    fb = law.names.index(law.feedback) if law.feedback else None
    a = law.A.copy()
    if fb is not None:
        e[fb] = 0.0  # the stored command's error is the command's, injected below
    total, m = 0.0, np.eye(len(law.names))
    for _ in range(steps):
        total += float(np.abs(law.C @ m) @ e)
        if fb is not None:
            total += float(abs((law.C @ m)[fb])) * e_u
        m = a @ m
    return total + e_u


def injection_l1(
    controller: Any, rig: Any, fields: tuple[str, ...], z0: float, about: tuple | None = None
) -> tuple[float, dict[str, float]]:
    """The l1 norms (m per unit) of the linearized closed loop's pulse responses from an
    error added to the command and to each controller state in ``fields``, to the
    position, at ``z0`` m; a nonlinear law linearized ``about`` its operating point there
    (:func:`maglevkit.control.design.controller_statespace`). Returns
    ``(l1_command, {field: l1})``."""
    lin = rig.linearize(z0)
    ts = rig.sample_time
    plant = sampled_plant(lin.a, lin.b, ts, rig.delay_samples)
    k = controller_statespace(controller, about=about)
    Ap, Bp, Cp = plant.A, plant.B, plant.C
    A = np.block([[Ap + Bp @ k.D[:, :1] @ Cp, Bp @ k.C], [k.B[:, :1] @ Cp, k.A]])
    C = np.hstack([Cp, np.zeros((1, k.nstates))])
    n_p = Ap.shape[0]
    if np.max(np.abs(np.linalg.eigvals(A))) >= 1.0:
        raise MaglevError(f"{controller.name}'s linearized closed loop at {z0:g} m is unstable")

    def l1(b: np.ndarray) -> float:
        total, x = 0.0, b.copy()
        for _ in range(int(round(L1_HORIZON / ts))):
            total += abs(float((C @ x)[0]))
            x = A @ x
        return total

    into_u = np.concatenate([Bp[:, 0], np.zeros(k.nstates)])
    names = controller.state_names
    return l1(into_u), {f: l1(np.eye(len(A))[n_p + names.index(f)]) for f in fields}


def position_bound(plan: FixedLaw, controller: Any, rig: Any, z0: float) -> float:
    """The derived bound on |z_fixed - z_double| in closed loop about ``z0``, m."""
    e_u, e_s = plan.update_errors()
    l1_u, l1_s = injection_l1(controller, rig, plan.law.names, z0)
    return 2.0 * (l1_u * e_u + sum(l1_s[n] * e_s[n] for n in plan.law.names))
