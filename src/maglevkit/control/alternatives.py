"""The design rules of the laws the paper's introduction names, beside its own.

:func:`full_design` is :func:`maglevkit.control.design.rig_design` plus one loop per law of
:data:`DESIGNS`, each designed from the stated :class:`~maglevkit.control.design.Specs` on
the same rig (the paper's PD pole pair, the force law, the linearization, the amplifier's
limits), with no gain set by hand:

==========================  ==============================================================
``pid``                     the PD's pole pair times the integral pole
                            ``pid_integral_pole``; bias from the force law at ``r``
``gain-scheduled``          the PD's pole pair placed at ``gs_nodes`` operating points over
                            ``[gs_z_lo, gs_z_hi]``
``feedback-linearization``  the PD's pole pair as the outer loop (``k1 = wc^2``,
                            ``k2 = 2 zeta wc``)
``sliding-mode``            ``smc_surface_pole``, ``smc_reaching_gain``,
                            ``smc_boundary_layer``
``lqg``                     Bryson's weights ``lqg_*`` (dlqr) and the noise levels (dlqe)
==========================  ==============================================================

The PD's pole pair is the one the paper's PD design found for ``pd_settling_time`` on the
sampled-data loop: ``wc = sqrt(b kp - a)`` from the designed PD's gain. The nonlinear laws
(gain schedule, inversion, boundary layer) are analysed linearized about their steady
state at the design point (:func:`operating_point`). A law the rig cannot take (LQG's
model holds at most two samples of delay; the force-law laws need a force law their
closed form fits) is left out of the design with the reason in ``Design.unavailable``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from maglevkit.control.base import Controller
from maglevkit.control.design import (
    Design,
    Specs,
    loop_report,
    max_current,
    min_current,
    pd_gains,
    rig_design,
)
from maglevkit.control.feedback_linearization import FeedbackLinearization
from maglevkit.control.force_model import FORCE_PARAMS, force_model_values
from maglevkit.control.gain_scheduled import GainScheduled
from maglevkit.control.lqg import LQG, MAX_STATES
from maglevkit.control.pid import PID
from maglevkit.control.sliding_mode import SlidingMode
from maglevkit.errors import MaglevError

#: Samples the steady state at the design point is sought over (:func:`operating_point`).
SETTLE_SAMPLES = 4000


@dataclasses.dataclass(frozen=True)
class Context:
    """What every rule reads: the rig, its design and the shared facts.

    Attributes
    ----------
    rig : Rig
    design : Design
        The paper's design on the rig (its PD fixes the pole pair).
    specs : Specs
    omega_c : float
        The PD's continuous pole pair's natural frequency, rad/s.
    limits : dict
        ``u_min``, ``u_max`` (A), the amplifier's.
    force : dict
        The force parameters (:func:`~maglevkit.control.force_model.force_model_values`).
    force_source : str
        Where they came from.
    """

    rig: Any
    design: Design
    specs: Specs
    omega_c: float
    limits: dict
    force: dict
    force_source: str


def _limits_sources() -> dict[str, str]:
    return {"u_max": "the rig's amplifier limits", "u_min": "the rig's amplifier limits"}


def _force_sources(ctx: Context) -> dict[str, str]:
    return {p.name: ctx.force_source for p in FORCE_PARAMS}


def _pid(ctx: Context) -> tuple[Controller, dict[str, str]]:
    d, wc, zeta = ctx.design, ctx.omega_c, ctx.specs.pd_damping
    p_i = -ctx.specs.pid_integral_pole
    kd = (2.0 * zeta * wc + p_i) / d.b
    kp = (wc**2 + 2.0 * zeta * wc * p_i + d.a) / d.b
    ki = wc**2 * p_i / d.b
    rule = "pd_settling_time, pd_damping (the PD's pole pair) and pid_integral_pole"
    pid = PID(d.sample_time, kp=kp, kD=kd, ki=ki,
              derivative_bandwidth=ctx.specs.derivative_bandwidth, **ctx.limits, **ctx.force)
    sources = {"kp": rule, "kD": rule, "ki": rule, "derivative_bandwidth": "derivative_bandwidth",
               **_limits_sources(), **_force_sources(ctx)}
    return pid, sources


def _gain_scheduled(ctx: Context) -> tuple[Controller, dict[str, str]]:
    s = ctx.specs
    z_lo, z_hi = s.gs_span(ctx.rig, ctx.design.z0)
    gs = GainScheduled(ctx.design.sample_time, nodes=s.gs_nodes, z_lo=z_lo, z_hi=z_hi,
                       omega_c=ctx.omega_c, zeta=s.pd_damping,
                       derivative_bandwidth=s.derivative_bandwidth, **ctx.limits, **ctx.force)
    sources = {"nodes": "gs_nodes", "z_lo": "gs_z_lo", "z_hi": "gs_z_hi",
               "omega_c": "pd_settling_time (the PD's pole pair)", "zeta": "pd_damping",
               "derivative_bandwidth": "derivative_bandwidth", **_limits_sources(),
               **_force_sources(ctx)}
    return gs, sources


def _feedback_linearization(ctx: Context) -> tuple[Controller, dict[str, str]]:
    wc, zeta = ctx.omega_c, ctx.specs.pd_damping
    fl = FeedbackLinearization(ctx.design.sample_time, k1=wc**2, k2=2.0 * zeta * wc,
                               derivative_bandwidth=ctx.specs.derivative_bandwidth,
                               **ctx.limits, **ctx.force)
    rule = "pd_settling_time, pd_damping (the PD's pole pair)"
    sources = {"k1": rule, "k2": rule, "derivative_bandwidth": "derivative_bandwidth",
               **_limits_sources(), **_force_sources(ctx)}
    return fl, sources


def _sliding_mode(ctx: Context) -> tuple[Controller, dict[str, str]]:
    d, s = ctx.design, ctx.specs
    smc = SlidingMode(d.sample_time, lam=-s.smc_surface_pole, eta=s.smc_reaching_gain,
                      phi=s.smc_boundary_layer, a_n=d.a, b_n=d.b,
                      derivative_bandwidth=s.derivative_bandwidth, **ctx.limits, **ctx.force)
    lin = "the linearization at z0"
    sources = {"lam": "smc_surface_pole", "eta": "smc_reaching_gain", "phi": "smc_boundary_layer",
               "a_n": f"{lin} (K_z / m)", "b_n": f"{lin} (K_i / m)",
               "derivative_bandwidth": "derivative_bandwidth", **_limits_sources(),
               **_force_sources(ctx)}
    return smc, sources


def _lqg(ctx: Context) -> tuple[Controller, dict[str, str]]:
    d, s = ctx.design, ctx.specs
    if d.delay_samples > MAX_STATES - 2:
        raise MaglevError(
            f"lqg models at most {MAX_STATES - 2} samples of delay; the rig has "
            f"delay_samples = {d.delay_samples}"
        )
    lqg = LQG(d.sample_time, z0=d.z0, i0=d.i0, a=d.a, b=d.b, delay=d.delay_samples,
              q_position=s.lqg_position, q_velocity=s.lqg_velocity,
              q_integral=s.lqg_integral, r_current=s.lqg_current,
              w_accel=s.lqg_accel_noise, v_position=s.lqg_position_noise, **ctx.limits)
    lin = "the linearization at z0"
    sources = {"z0": "the rig's design_z0", "i0": "the equilibrium current at z0",
               "a": f"{lin} (K_z / m)", "b": f"{lin} (K_i / m)", "delay": "the rig's delay_samples",
               "q_position": "lqg_position", "q_velocity": "lqg_velocity",
               "q_integral": "lqg_integral", "r_current": "lqg_current",
               "w_accel": "lqg_accel_noise", "v_position": "lqg_position_noise",
               **_limits_sources()}
    return lqg, sources


#: Each law's design rule by its CLI name, in the order ``maglev compare`` lists them.
DESIGNS: dict[str, Callable[[Context], tuple[Controller, dict[str, str]]]] = {
    "pid": _pid,
    "gain-scheduled": _gain_scheduled,
    "feedback-linearization": _feedback_linearization,
    "sliding-mode": _sliding_mode,
    "lqg": _lqg,
}

#: The laws that are affine in their state and inputs (limits lifted): analysed exactly.
AFFINE = ("lqg",)


def operating_point(controller: Controller, z0: float) -> tuple[np.ndarray, float, float]:
    """The controller's steady state with the reading and the command held at ``z0`` m:
    ``(state (n_s,), z0, z0)``, after :data:`SETTLE_SAMPLES` samples from a reset there."""
    c = controller.copy()
    c.reset(1, z0)
    for _ in range(SETTLE_SAMPLES):
        c.update(z0, z0)
    return c.state[0], z0, z0


def _context(rig: Any, d: Design, specs: Specs, kp: float) -> Context:
    """The rules' :class:`Context` on ``rig`` from its design ``d`` and the PD's ``kp``, A/m
    (which fixes the pole pair)."""
    omega_c = math.sqrt(max(d.b * kp - d.a, 0.0))
    force, force_source = force_model_values(rig)
    limits = {"u_max": max_current(rig), "u_min": min_current(rig)}
    return Context(rig, d, specs, omega_c, limits, force, force_source)


@functools.lru_cache(maxsize=64)
def _pd_kp(a: float, b: float, ts: float, settling: float, damping: float, bandwidth: float,
           delay: int) -> float:
    """The PD design's ``kp``, A/m (:func:`~maglevkit.control.design.pd_gains`, cached: a
    sweep over another law's specifications redesigns only that law)."""
    specs = Specs(pd_settling_time=settling, pd_damping=damping, derivative_bandwidth=bandwidth)
    return float(pd_gains(a, b, ts, specs, delay)["kp"])


def design_one(rig: Any, name: str, specs: Specs | None = None) -> Controller:
    """The controller ``name`` of :data:`DESIGNS` designed on ``rig``, without the loop
    analysis (a sweep's): the same gains as :func:`full_design`'s.

    Raises
    ------
    MaglevError
        For a law the rig cannot take.
    """
    specs = Specs() if specs is None else specs
    lin = rig.linearize(rig.design_z0)
    kp = _pd_kp(lin.a, lin.b, rig.sample_time, specs.pd_settling_time, specs.pd_damping,
                specs.derivative_bandwidth, rig.delay_samples)
    d = Design(lin.z0, lin.i0, lin.a, lin.b, rig.sample_time, specs, {}, rig.delay_samples)
    return DESIGNS[name](_context(rig, d, specs, kp))[0]


def full_design(rig: Any, z0: float | None = None, specs: Specs | None = None) -> Design:
    """:func:`~maglevkit.control.design.rig_design` with every law of :data:`DESIGNS` added.

    Raises
    ------
    MaglevError
        For bad specifications (as the paper's design does).
    """
    specs = Specs() if specs is None else specs
    d = rig_design(rig, z0, specs)
    ctx = _context(rig, d, specs, d.loops["pd"].controller.parameters()["kp"])
    loops, unavailable = dict(d.loops), dict(d.unavailable)
    for name, rule in DESIGNS.items():
        try:
            controller, sources = rule(ctx)
        except MaglevError as exc:
            unavailable[name] = str(exc)
            continue
        about = None if name in AFFINE else operating_point(controller, d.z0)
        loops[name] = loop_report(controller, sources, d.a, d.b, d.delay_samples, about)
    return dataclasses.replace(d, loops=loops, unavailable=unavailable)
