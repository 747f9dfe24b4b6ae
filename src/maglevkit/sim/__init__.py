"""The sampled-data simulator: scenarios, the compiled closed-loop engine, trajectories, metrics.

>>> from maglevkit.sim import Scenario, simulate
>>> traj = simulate(rig, controller, Scenario(duration=3.0, setpoint=1.2e-3))  # doctest: +SKIP
>>> traj.outcome, traj.metrics.settling_time                                      # doctest: +SKIP
"""

from maglevkit.sim.engine import OutcomeRules, Save, simulate
from maglevkit.sim.metrics import METRIC_NAMES, Metrics, step_metrics
from maglevkit.sim.scenario import Scenario, Signals
from maglevkit.sim.trajectory import CHANNELS, OUTCOMES, Trajectory

__all__ = [
    "CHANNELS",
    "METRIC_NAMES",
    "OUTCOMES",
    "Metrics",
    "OutcomeRules",
    "Save",
    "Scenario",
    "Signals",
    "Trajectory",
    "simulate",
    "step_metrics",
]
