"""How far PIL may part from SIL: the bound :func:`maglevkit.firmware.pil.pil` states.

The base is one A/D code of position at the set-point (:func:`code_bound`): on a rig
whose board reads what the simulator reads and latches on the timer's grid (``delay_samples
= 1``, no feedthrough compensation) the two runs agree exactly, and a code is what one
flipped reading would cost. Two things the board does differently add to it, each as a
sequence of small errors fed to the closed loop linearized at the set-point, whose pulse
response's l1 norm is the worst-case gain from a bounded sequence (as
:mod:`maglevkit.export.bound` does for fixed point, with its factor 2 for the plant's
nonlinearity and the second-order terms):

* feedthrough compensation: the board subtracts ``round(gamma u)`` whole codes
  (``firmware/core/fw.c``), the simulator ``comp u`` volts, so each reading differs by up
  to half a code;
* the no-delay mode (``delay_samples = 0``): the D/A takes each command the tick's time
  ``tau`` after the sample, where SIL applies it at the instant; for ``tau`` the plant
  keeps the previous command, which adds ``exp(A (Ts - tau)) int_0^tau exp(A s) ds B
  (u[k-1] - u[k])`` to the sampled plant's state: the pulse response's magnitude,
  convolved with SIL's steps ``|u[k] - u[k-1]|``, bounds its effect at each sample. Until
  SIL's magnet first leaves its support the steps count for nothing: in the model (the
  force a function of the current and the position) a magnet resting through the periods
  before and after sample k had a force below its weight with both u[k-1] and u[k], so
  the board's magnet rests too, whenever within the period the command changes.

The linear model is the design's (:func:`maglevkit.control.design.closed_loop`: the
current as the input, the coil's lag left out; a nonlinear law linearized about its
operating point at the set-point, :func:`maglevkit.control.alternatives.operating_point`),
so the bound holds to first order.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.linalg import expm

from maglevkit.control import alternatives
from maglevkit.control.design import (
    closed_loop,
    controller_statespace,
    plant_statespace,
    sampled_plant,
)
from maglevkit.export.affine import AFFINE_LAWS
from maglevkit.plant import kernels

#: s: the closed loop's pulse responses are summed over this long (they have decayed).
L1_HORIZON = 5.0
#: The factor on the linear terms for the plant's nonlinearity (as export.bound's).
NONLINEAR_FACTOR = 2.0


def code_bound(rig: Any, setpoint: float) -> float:
    """One A/D code of calibrated position at ``setpoint`` m, m (the calibration's slope
    times the A/D step, at the set-point's reading)."""
    sp = rig.sensor_params()
    step = (sp[kernels.SP.adc_hi] - sp[kernels.SP.adc_lo]) / sp[kernels.SP.adc_levels]
    v = float(kernels.sensor_voltage(sp, setpoint, float(rig.equilibrium_current(setpoint))))
    return abs(float(kernels.calibrate(sp, v + step, 0.0)) - float(kernels.calibrate(sp, v, 0.0)))


def _pulse(a: np.ndarray, c: np.ndarray, b: np.ndarray, steps: int) -> np.ndarray:
    """The magnitude of the pulse response ``|c a^n b|``, n = 0 .. steps - 1 (steps,)."""
    out, x = np.empty(steps), b.copy()
    for n in range(steps):
        out[n] = abs(float((c @ x)[0]))
        x = a @ x
    return out


def late_command_input(a: float, b: float, sample_time: float, tau: float) -> np.ndarray:
    """The sampled plant's state added per ampere of ``u[k-1] - u[k]`` when the command
    reaches the plant ``tau`` s after the sample instant (2,): ``exp(A (Ts - tau)) int_0^tau
    exp(A s) ds B`` of the continuous plant ``[dz, dz']`` (:func:`plant_statespace`)."""
    p = plant_statespace(a, b)
    m = np.zeros((3, 3))
    m[:2, :2], m[:2, 2:] = p.A, p.B
    held = expm(m * tau)[:2, 2]
    return expm(p.A * (sample_time - tau)) @ held


def sil_bound(
    rig: Any,
    controller: Any,
    setpoint: float,
    tau: float = 0.0,
    u_sil: Any = None,
    z_sil: Any = None,
) -> float:
    """The stated bound on |z_PIL - z_SIL|, m (module docstring).

    Parameters
    ----------
    rig : maglevkit.plant.Rig
        The board's rig.
    controller : maglevkit.control.base.Controller
        The designed controller.
    setpoint : float
        m.
    tau : float
        s, the tick's longest time from the sample to the D/A load (no-delay mode only).
    u_sil, z_sil : numpy.ndarray (n,), optional
        SIL's command, A, and true position, m, at each sample (no-delay mode only;
        without ``z_sil`` every step counts).

    Returns
    -------
    float
        m; ``inf`` when a term applies and the linearized closed loop is unstable (the
        literal TDC on the MagnetoShield's 5 ms).
    """
    base = code_bound(rig, setpoint)
    compensated = float(rig.sensor_params()[kernels.SP.comp]) != 0.0
    at_once = int(rig.delay_samples) == 0
    if not (compensated or at_once):
        return base
    lin = rig.linearize(setpoint)
    ts = float(rig.sample_time)
    affine = controller.name in AFFINE_LAWS + alternatives.AFFINE
    about = None if affine else alternatives.operating_point(controller, setpoint)
    loop = closed_loop(controller, lin.a, lin.b, int(rig.delay_samples), about=about)
    a, c = np.asarray(loop.A), np.asarray(loop.C)
    if np.max(np.abs(np.linalg.eigvals(a))) >= 1.0:
        return math.inf  # the linearized loop diverges: no first-order bound
    steps = int(round(L1_HORIZON / ts))
    extra = 0.0
    if compensated:
        plant = sampled_plant(lin.a, lin.b, ts, int(rig.delay_samples))
        k = controller_statespace(controller, about=about)
        into = np.concatenate([(plant.B @ k.D[:, :1])[:, 0], k.B[:, 0]])
        extra += float(_pulse(a, c, into, steps).sum()) * 0.5 * base
    if at_once and u_sil is not None and len(u_sil):
        into = np.zeros(a.shape[0])
        into[:2] = late_command_input(lin.a, lin.b, ts, tau)
        steps_u = np.abs(np.diff(np.asarray(u_sil, dtype=float), prepend=0.0))
        if z_sil is not None:
            off = np.flatnonzero(np.asarray(z_sil) > rig.stops.z_min)
            steps_u[: max((off[0] if off.size else steps_u.size + 1) - 1, 0)] = 0.0
        extra += float(np.convolve(steps_u, _pulse(a, c, into, steps))[: steps_u.size].max())
    return base + NONLINEAR_FACTOR * extra
