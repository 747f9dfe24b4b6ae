"""One run of a given controller: what ``maglev simulate`` runs.

It takes the controller built (designed, read back from the design cache, or a C export),
so it needs no design machinery; :func:`maglevkit.experiments.paper.run` runs a designed
controller by name.
"""

from __future__ import annotations

from maglevkit.memory import BUDGET_MB
from maglevkit.sim import Scenario, simulate


def single_run(
    rig,
    controller,
    setpoint: float,
    duration: float,
    *,
    spikes=(),
    force_impulses=(),
    mass_steps=(),
    seed: int = 0,
    design_rig=None,
    memory_budget: float = BUDGET_MB,
):
    """One run of ``controller`` on ``rig``: a step to ``setpoint`` m at the control start.

    ``spikes`` ((time s, m), ...), ``force_impulses`` ((time s, N s), ...) and
    ``mass_steps`` ((time s, kg), ...) as in :class:`maglevkit.sim.Scenario`; ``seed``
    seeds the sensor noise. The controller is set up on ``design_rig`` (its calibration and
    volts per ampere; default ``rig``, see :func:`maglevkit.sim.simulate`'s ``nominal``).
    ``memory_budget`` MB as in :func:`maglevkit.sim.simulate`. Returns a one-run Trajectory.
    """
    sc = Scenario(
        duration=duration,
        setpoint=setpoint,
        spikes=tuple(spikes),
        force_impulses=tuple(force_impulses),
        mass_steps=tuple(mass_steps),
        seed=seed,
    )
    return simulate(rig, controller, sc, nominal=design_rig, memory_budget=memory_budget)


def step_time(rig) -> float:
    """When the set-point step happens: the rig's control start, s."""
    return float(rig.control_start)
