"""Everything at once: the section-4 experiments, Fig. 5's comparison, the claims and the
sensitivity study, as one :class:`Reproduction`.

It sits above :mod:`maglevkit.experiments.paper` (the experiments) and
:mod:`maglevkit.experiments.sensitivity` (the ladder of rigs, which reruns those
experiments), so neither of them imports the other's caller.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from maglevkit.experiments import sensitivity, signals
from maglevkit.experiments.catalog import APPENDIX_TDCS, load_rig
from maglevkit.experiments.claims import force_theory_vs_exp
from maglevkit.experiments.paper import (
    ALL_CONTROLLERS,
    EVENT_CONTROLLERS,
    LABELS,
    TDC_READINGS,
    DisturbanceRun,
    LoadRun,
    Plan,
    StepResponses,
    Sweep,
    controllers,
    events,
    readings_summary,
    section2_data,
    simulated_claims,
    step_responses,
    sweep,
    tdc_claims,
)


@dataclass(frozen=True)
class Reproduction:
    """Every section-4 experiment, the claims and the sensitivity study.

    Attributes
    ----------
    rig : Rig
        The rig the experiments ran on (the true plant).
    plan : Plan
    steps : dict of str to StepResponses
        Figs. 10a, 10b, 11 per controller.
    sweeps : dict of str to Sweep
        The operating range per controller.
    disturbances : dict of (str, str) to DisturbanceRun
        Fig. 12 per (controller, kind), kind ``spike`` or ``impulse``.
    loads : dict of (str, str) to LoadRun
        Fig. 13 per (controller, kind), kind ``start`` or ``step``.
    section2 : dict of str to Any
        Section 2's figures as data
        (:func:`~maglevkit.experiments.paper.section2_data`); ``fig5_theory_vs_eq3`` is the
        data of claim ``force-theory-vs-exp``.
    sensitivity : list of sensitivity.Row
    claims : tuple of Claim
        In :data:`~maglevkit.experiments.claims.CLAIM_IDS` order; each TDC claim once per
        reading of eq. (20) (:data:`~maglevkit.experiments.paper.TDC_READINGS`).
    alternatives : dict of str to tuple of Claim
        Per appendix TDC of :data:`~maglevkit.experiments.catalog.APPENDIX_TDCS`:
        :func:`~maglevkit.experiments.paper.tdc_claims` judged on it.
    readings : dict
        :func:`~maglevkit.experiments.paper.readings_summary`: per reading whether it is
        consistent with the paper's Figs. 11 and 13, and the one the evidence favours.
    calibration : CalibrationCurve
        The sensor's calibration curve (:func:`~maglevkit.experiments.signals.calibration_curve`).
    estimates : dict of str to ObserverEstimates
        Per reading's TDC, its estimates over the Fig. 11 step nearest the plan's
        ``event_setpoint`` (the paper's: 1.5 mm).
    """

    rig: Any
    plan: Plan
    steps: dict[str, StepResponses]
    sweeps: dict[str, Sweep]
    disturbances: dict[tuple[str, str], DisturbanceRun]
    loads: dict[tuple[str, str], LoadRun]
    section2: dict[str, Any]
    sensitivity: list
    claims: tuple
    alternatives: dict[str, tuple]
    readings: dict
    calibration: Any = None
    estimates: dict = field(default_factory=dict)

    def estimate_run(self, name: str):
        """The one-run step response of ``name`` the estimates were replayed on."""
        s = self.steps[name]
        return s.traj[int(np.argmin(np.abs(s.setpoints - self.plan.event_setpoint)))]

    @property
    def nominal(self):
        """The rig the controllers were designed on: ``plan.design_rig``, or :attr:`rig`."""
        return self.rig if self.plan.design_rig is None else self.plan.design_rig

    def ranges_mm(self) -> dict[str, dict]:
        """claims.json's ``operating_range_mm``: per controller, :meth:`Sweep.to_dict`."""
        return {name: s.to_dict() for name, s in self.sweeps.items()}


def reproduce(rig=None, plan: Plan | None = None, progress=None, ready=None) -> Reproduction:
    """Run every experiment of section 4, Fig. 5's comparison and the sensitivity study.

    Parameters
    ----------
    rig : Rig, optional
        Default ``Rig.paper()``.
    plan : Plan, optional
        Default ``Plan()``; ``Plan.quick()`` for a short run.
    progress : Progress, optional
        Stepped after each experiment; :func:`steps_total` gives the count.
    ready : callable, optional
        ``ready(part, value)`` as each part is whole, while the rest runs (``maglev
        reproduce`` draws its figures then): ``("steps", steps)``, ``("sweeps", sweeps)``,
        ``("events", (disturbances, loads))``, ``("section2", section2)``, as in
        :class:`Reproduction`.

    Returns
    -------
    Reproduction
    """
    rig = load_rig() if rig is None else rig
    plan = Plan() if plan is None else plan

    def done(label: str) -> None:
        if progress is not None:
            progress.step(label)

    def whole(part: str, value) -> None:
        if ready is not None:
            ready(part, value)

    steps = {}
    for name in ALL_CONTROLLERS:
        steps[name] = step_responses(rig, name, plan)
        done(f"step responses: {LABELS[name]}")
    whole("steps", steps)
    sweeps = {}
    for name in ALL_CONTROLLERS:
        sweeps[name] = sweep(rig, name, plan)
        done(f"operating range: {LABELS[name]} {sweeps[name].range.describe()}")
    whole("sweeps", sweeps)
    disturbances, loads = {}, {}
    for name in EVENT_CONTROLLERS:
        d, ld = events(rig, (name,), plan)
        disturbances |= d
        loads |= ld
        done(f"disturbance and added mass: {LABELS[name]}")
    whole("events", (disturbances, loads))
    forces = section2_data(rig, map_grid=plan.map_grid)
    force = forces["fig5_theory_vs_eq3"]
    done("section 2: Figs. 2-5")
    whole("section2", forces)
    study = sensitivity.study(rig, plan, sensitivity.variants(plan.variants), progress,
                              base=(steps, sweeps, disturbances, loads))
    judged = (
        *simulated_claims(steps, sweeps, disturbances, loads, plan),
        force_theory_vs_exp(force.theory, force.experiment),
    )
    base = "not a closed-loop claim: judged on the rig's two force laws"
    judged = tuple(
        replace(
            claim,
            assumptions=f"sensitivity ladder: {sensitivity.assumptions(study, claim.key)}"
            if claim.key in study[0].claims
            else base,
        )
        for claim in judged
    )
    alternatives = {
        name: tdc_claims(name, sweeps, disturbances, loads, plan) for name in APPENDIX_TDCS
    }
    nominal = rig if plan.design_rig is None else plan.design_rig
    designed = controllers(nominal, plan.specs)
    repro = Reproduction(
        rig,
        plan,
        steps,
        sweeps,
        disturbances,
        loads,
        forces,
        study,
        judged,
        alternatives,
        readings_summary(judged),
        signals.calibration_curve(rig, nominal),
    )
    rest = signals.rest_reading(rig, nominal)
    for name in TDC_READINGS:
        repro.estimates[name] = signals.observer_estimates(
            designed[name], repro.estimate_run(name), rest
        )
    return repro


def steps_total(plan: Plan) -> int:
    """How many progress steps :func:`reproduce` takes with ``plan``."""
    n_variants = len(sensitivity.variants(plan.variants))
    return 2 * len(ALL_CONTROLLERS) + len(EVENT_CONTROLLERS) + 1 + n_variants
