"""The paper's section-4 experiments on the simulated rig, as functions that return data.

Every experiment runs the default controllers of
:func:`maglevkit.control.design.default_controllers` on a :class:`~maglevkit.plant.Rig`
through :func:`maglevkit.sim.simulate`, one batch call per controller (the set-points or
masses of a figure are the runs of one batch).

=================  =====================================================================
Fig. 10a / 10b     :func:`step_responses` of ``pd`` / ``mpd`` over set-points 1-2 mm
Fig. 11            :func:`step_responses` of ``tdc`` (and the alternative TDCs)
operating range    :func:`sweep`: set-points 0.6-2.6 mm in 0.1 mm steps, :class:`HoldRule`
Fig. 12            :func:`disturbance_run`: a 3 mm one-sample spike on the measured
                   position at 5 s (the paper's reading), or a force impulse
Fig. 13            :func:`load_run`: 2.2 g from the start, or as a step at 5 s
Figs. 2-5          :func:`section2_data` (from :mod:`maglevkit.experiments.section2`)
claims             :func:`simulated_claims` (every experiment at once, with the sensitivity
                   study: :func:`maglevkit.experiments.reproduction.reproduce`)
=================  =====================================================================

The choices the paper leaves open (durations, the set-point of Figs. 12-13, the hold
band, the force impulse) are fields of :class:`Plan` with documented defaults; see
``docs/reproduction.md``. Every time is in s, every position in m, every mass in kg.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace
from typing import Any

import control
import numpy as np

from maglevkit.control import alternatives, designed
from maglevkit.control.design import rig_design
from maglevkit.control.specs import Specs
from maglevkit.errors import MaglevError
from maglevkit.experiments import claims as C
from maglevkit.experiments import section2
from maglevkit.experiments.catalog import (
    ALL_CONTROLLERS,
    ALTERNATIVES,
    CHOICES,
    LABELS,
    TDC_READINGS,
    TDC_VARIANTS,
)
from maglevkit.experiments.claims import (
    Load,
    OperatingRange,
    Recovery,
    operating_range,
)
from maglevkit.experiments.single import step_time
from maglevkit.memory import BUDGET_MB
from maglevkit.plant.rigmap import RigMap
from maglevkit.sim import Save, Scenario, simulate
from maglevkit.units import MM
from maglevkit.validate import in_range, positive


def design(rig, specs=None, fixed=()):
    """The design of ``rig`` (:func:`maglevkit.control.design.rig_design`) for ``specs``, cached.

    The design depends only on the rig and the specifications (frozen, hashable trees), so
    every experiment on one rig with one set of specifications shares it. Its ``loops``
    hold each controller's gains, poles and margins.

    Parameters
    ----------
    rig : Rig
    specs : Specs, optional
        Default ``Specs()``, the stated specifications of ``docs/control.md``.
    fixed : tuple of Controller
        Controllers that replace the designed ones of their names (:attr:`Plan.fixed`, from
        controller files); their loops are analysed on the same linearization.
    """
    designed = _design(rig, _specs(specs))
    return designed.with_controllers(fixed, "a controller file") if fixed else designed


@functools.lru_cache(maxsize=16)
def _design(rig, specs):
    return rig_design(rig, specs=specs)


def controllers(rig, specs=None, fixed=()) -> dict[str, Any]:
    """The designed controllers of ``rig`` for ``specs`` (default ``Specs()``), copies,
    keyed by :data:`ALL_CONTROLLERS`, those of ``fixed`` in place of the designed ones.

    Without ``fixed``, the same controllers as
    :func:`maglevkit.control.design.default_controllers`.
    """
    out = dict(designed.kept(rig, None, _specs(specs), lambda: _design(rig, _specs(specs))
                             .controllers()))
    out.update({c.name: c.copy() for c in fixed})
    return out


@functools.lru_cache(maxsize=16)
def full_design(rig, specs=None):
    """The design of ``rig`` with every law of :data:`CHOICES`
    (:func:`maglevkit.control.alternatives.full_design`), cached like :func:`design`."""
    return alternatives.full_design(rig, specs=_specs(specs))


def controller_named(rig, name: str, specs=None, fixed=()):
    """The designed controller ``name`` (one of :data:`CHOICES`) of ``rig``, a copy; one of
    ``fixed`` in its place if it has that name.

    Raises
    ------
    MaglevError
        For an unknown name, or a law the rig cannot take (the design says why).
    """
    for c in fixed:
        if c.name == name:
            return c.copy()
    if name in ALL_CONTROLLERS:
        return controllers(rig, specs)[name]
    if name not in ALTERNATIVES:
        raise MaglevError(f"--controller must be one of {', '.join(CHOICES)}; got {name!r}")
    d = full_design(rig, _specs(specs))
    if name in d.unavailable:
        raise MaglevError(f"--controller {name}: {d.unavailable[name]}")
    return d.loops[name].controller.copy()


def _specs(specs):
    return Specs() if specs is None else specs


# --------------------------------------------------------------------------------------
# The plan: every open choice, with its default
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HoldRule:
    """When a set-point counts as *held*, or only *stable* (``docs/reproduction.md``).

    A run is **stable** when its outcome is ``levitating`` and, from ``settle`` s after the
    set-point step to the end of the run, the true position stays within ``steady_band`` m
    of its final value (the mean over the last 0.2 s). It **holds** its set-point r when it
    is stable and, over the same window, the true position stays within ``band`` m of r:
    the tracking band of a positioning stage.

    Parameters
    ----------
    settle : float
        Time after the step before the bands apply, s (> 0). The default, 2 s, is twice
        the 2 % settling time of the reference model (wn = 4.5 rad/s, zeta = 0.89).
    band : float
        The tracking band's half-width, m (> 0); default 0.1 mm, a tenth of the paper's
        1 mm travel (claims.json's ``hold_band_mm``).
    steady_band : float
        Half-width of the steadiness band around the final value, m (> 0); default 0.1 mm.
    """

    settle: float = 2.0
    band: float = 0.1e-3
    steady_band: float = 0.1e-3

    def __post_init__(self) -> None:
        positive("settle", self.settle)
        positive("band", self.band)
        positive("steady_band", self.steady_band)

    def describe(self) -> str:
        """The rule in one sentence, with its numbers."""
        return (
            f"levitating, and from {self.settle:g} s after the set-point step to the end of "
            f"the run within ±{self.steady_band * 1e3:g} mm of its final value (stable) and "
            f"within ±{self.band * 1e3:g} mm of the set-point (the tracking band)"
        )

    def _window(self, traj, step_time: float) -> np.ndarray:
        return traj.time >= step_time + self.settle - 1e-9

    def stable(self, traj, step_time: float) -> np.ndarray:
        """Which runs of ``traj`` are levitating and steady, (n,) bool."""
        after = self._window(traj, step_time)
        final = traj.metrics.final_value[:, None]
        inside = np.all(np.abs(traj.z[:, after] - final) <= self.steady_band, axis=1)
        return (traj.outcome == "levitating") & inside

    def tracking_error(self, traj, step_time: float) -> np.ndarray:
        """The largest |z - r| of each run over the window, m, (n,)."""
        after = self._window(traj, step_time)
        return np.max(np.abs(traj.z[:, after] - traj.r[:, after]), axis=1)

    def held(self, traj, step_time: float) -> np.ndarray:
        """Which runs of ``traj`` hold their set-point: stable and inside the band, (n,) bool."""
        return self.stable(traj, step_time) & (self.tracking_error(traj, step_time) <= self.band)


#: The design point the operating range is anchored at, m (the paper's z0 = 1 mm);
#: :meth:`Plan.for_rig` moves it to a rig's own.
ANCHOR = 1.0e-3

#: The tracking bands, m, the report shows each controller's range under (besides the
#: stability rule alone): so a reader sees how the verdicts depend on the band.
REPORT_BANDS: tuple[float, ...] = (0.05e-3, 0.1e-3, 0.25e-3, 0.5e-3)


def _grid(lo: float, hi: float, step: float) -> tuple[float, ...]:
    n = int(round((hi - lo) / step)) + 1
    return tuple(round(lo + k * step, 9) for k in range(n))


@dataclass(frozen=True)
class Plan:
    """The sizes and open choices of the reproduction.

    Parameters
    ----------
    step_setpoints : tuple of float
        Set-points of Figs. 10-11, m.
    sweep_setpoints : tuple of float
        Set-points of the operating-range sweep, m (<= 0.1 mm apart).
    step_duration : float
        Length of a step-response or sweep run, s.
    event_duration : float
        Length of a Fig. 12 or 13 run, s.
    event_setpoint : float
        Set-point of Figs. 12-13, m: the middle of the paper's TDC range.
    event_time : float
        When the disturbance or the mass step happens, s (paper: 5 s).
    spike : float
        The measured-position spike of Fig. 12, m (paper: 3 mm, one sample).
    force_impulse : float
        The alternative disturbance, N s: a downward knock on the magnet (negative).
    added_mass : float
        The load of Fig. 13, kg (paper: 2.2 g).
    anchor : float
        The design point the operating range is anchored at, m (paper: 1 mm).
    hold : HoldRule
        The operating-range rule.
    recovery_window : float
        The final window over which a disturbed run must be back near its
        pre-disturbance position, s.
    map_grid : (int, int), optional
        A coarser grid (points in x, in z) for section 2's force maps; ``None``: theirs.
    variants : tuple of str, optional
        Names of the sensitivity rungs to run (:data:`~maglevkit.experiments.sensitivity.VARIANTS`);
        ``None``: all.
    specs : Specs, optional
        The design specifications (:class:`~maglevkit.control.design.Specs`) of every
        controller, the sensitivity rungs' included; ``None``: the defaults.
    design_rig : Rig, optional
        The rig the controllers are designed on; ``None``: the rig each experiment
        simulates. A different one makes a model error: the sensitivity study's
        ``eq2-plant`` rung designs on the base rig and simulates a plant whose force
        follows eq. (2).
    fixed : tuple of Controller
        Controllers (from controller files, ``--controller-file``) run instead of the
        designed ones of their names in every experiment, the sensitivity rungs included:
        they keep their gains on every rung.
    """

    step_setpoints: tuple[float, ...] = (1.0e-3, 1.25e-3, 1.5e-3, 1.75e-3, 2.0e-3)
    sweep_setpoints: tuple[float, ...] = field(
        default_factory=lambda: tuple(s * MM for s in _grid(0.6, 2.6, 0.1))
    )
    step_duration: float = 4.0
    event_duration: float = 10.0
    event_setpoint: float = 1.5e-3
    event_time: float = 5.0
    spike: float = 3.0e-3
    force_impulse: float = -0.5e-3
    added_mass: float = 2.2e-3
    anchor: float = ANCHOR
    hold: HoldRule = field(default_factory=HoldRule)
    recovery_window: float = 1.0
    map_grid: tuple[int, int] | None = None
    variants: tuple[str, ...] | None = None
    specs: Any = None
    design_rig: Any = None
    fixed: tuple = ()

    def __post_init__(self) -> None:
        positive("step_duration", self.step_duration)
        positive("event_duration", self.event_duration)
        in_range("event_time", self.event_time, 0.0, self.event_duration, "s")
        positive("recovery_window", self.recovery_window)
        sweep = np.asarray(self.sweep_setpoints)
        if sweep.size < 2 or np.any(np.diff(sweep) <= 0):
            raise MaglevError("sweep_setpoints must be >= 2 increasing set-points")

    @classmethod
    def quick(cls) -> Plan:
        """A short plan for tests: fewer step set-points, shorter runs, two rungs; the sweep
        keeps its 0.1 mm step, so every edge check is judged as in the full plan."""
        return cls(
            step_setpoints=(1.0e-3, 2.0e-3),
            sweep_setpoints=tuple(s * MM for s in _grid(0.6, 2.6, 0.1)),
            step_duration=3.0,
            event_duration=4.0,
            event_time=2.5,
            hold=HoldRule(settle=1.5),
            recovery_window=0.5,
            map_grid=(7, 9),
            variants=("ideal", "base"),
        )

    def for_rig(self, rig) -> Plan:
        """This plan, made for the paper's rig, mapped to ``rig``'s range by
        :class:`~maglevkit.plant.rigmap.RigMap` about :attr:`anchor`: the set-points
        and the sweep (its number of points, or more so that they stay no farther apart
        than the paper's) about the rig's ``design_z0``, the spike and the hold rule's
        bands by its scale, the added mass by the mass ratio, the force impulse by both.
        Times are kept; the paper's rig maps to this plan unchanged.
        """
        m = RigMap.to(rig, self.anchor)
        if m.identity:
            return self
        return replace(
            self,
            step_setpoints=m.positions(self.step_setpoints),
            sweep_setpoints=m.sweep(self.sweep_setpoints),
            event_setpoint=m.position(self.event_setpoint),
            spike=m.length(self.spike),
            force_impulse=m.impulse(self.force_impulse),
            added_mass=m.mass(self.added_mass),
            anchor=m.z0,
            hold=m.hold(self.hold),
        )

    def to_rows(self) -> list[tuple[str, str]]:
        """``(name, value with unit)`` for the report's parameter table."""
        mm = ", ".join(f"{s * 1e3:g}" for s in self.step_setpoints)
        sw = np.asarray(self.sweep_setpoints) * 1e3
        return [
            ("step-response set-points", f"{mm} mm"),
            (
                "sweep set-points",
                f"{sw[0]:g} to {sw[-1]:g} mm, step {np.diff(sw).max():.2g} mm",
            ),
            ("step / sweep run length", f"{self.step_duration:g} s"),
            ("Figs. 12-13 run length", f"{self.event_duration:g} s"),
            ("Figs. 12-13 set-point", f"{self.event_setpoint * 1e3:g} mm"),
            ("disturbance / mass-step time", f"{self.event_time:g} s"),
            ("measurement spike (paper's Fig. 12)", f"{self.spike * 1e3:g} mm, one sample"),
            ("force impulse (alternative)", f"{self.force_impulse * 1e3:g} mN s"),
            ("added mass (Fig. 13)", f"{self.added_mass * 1e3:g} g"),
            ("hold rule", self.hold.describe()),
            ("recovery window", f"last {self.recovery_window:g} s of the run"),
            *self._spec_rows(),
        ]

    def _spec_rows(self) -> list[tuple[str, str]]:
        """One row per design specification changed from its default (none by default)."""
        changed = {} if self.specs is None else self.specs.changed()
        return [(f"design specification {name}", str(value)) for name, value in changed.items()]


# --------------------------------------------------------------------------------------
# Running batches
# --------------------------------------------------------------------------------------


def run(rig, name: str, scenario, every: int = 1, specs=None, design_rig=None,
        memory_budget: float = BUDGET_MB, fixed=()):
    """One batch call: the designed controller ``name`` of ``rig`` on ``scenario``.

    Parameters
    ----------
    rig : Rig
    name : str
        One of :data:`ALL_CONTROLLERS`.
    scenario : Scenario
        Possibly a batch (array set-point, added mass or seed).
    every : int
        Keep every ``every``-th sample in the trajectory (the metrics and outcomes are
        computed by the engine at full resolution either way).
    specs : Specs, optional
        The design specifications; default ``Specs()``.
    design_rig : Rig, optional
        The nominal rig: the controller is designed on it and reads the sensor and drives
        the amplifier through its calibration and volts per ampere, while ``rig`` is the
        true plant (``simulate``'s ``nominal``); default ``rig`` itself.
    memory_budget : float
        MB, as in :func:`maglevkit.sim.simulate`.
    fixed : tuple of Controller
        Controllers run instead of the designed ones of their names (:attr:`Plan.fixed`).

    Returns
    -------
    Trajectory
    """
    designed = controller_named(rig if design_rig is None else design_rig, name, specs, fixed)
    return simulate(rig, designed, scenario, save=Save(every=every), nominal=design_rig,
                    memory_budget=memory_budget)


@dataclass(frozen=True)
class StepResponses:
    """Figs. 10-11: one controller's step responses.

    Attributes
    ----------
    controller : str
    setpoints : ndarray, shape (k,)
        m.
    traj : Trajectory
        k runs.
    held : ndarray of bool, shape (k,)
        :class:`HoldRule` applied to each run.
    settling_step_info : ndarray, shape (k,)
        The 2 % settling time of each run computed by :func:`control.step_info` on the
        same samples (z - z0 against t - t_step, final value = the metrics' final value),
        s; a cross-check of :attr:`Trajectory.metrics.settling_time`.
    """

    controller: str
    setpoints: np.ndarray
    traj: Any
    held: np.ndarray
    settling_step_info: np.ndarray


def step_info_settling(traj, start: float) -> np.ndarray:
    """The 2 % settling time of each run by :func:`control.step_info`, s, (n,).

    Uses the true position from ``start`` on, shifted to start at 0, with
    ``yfinal`` = the final value of :class:`~maglevkit.sim.Metrics` minus the start value.
    NaN for a run whose step size is zero.
    """
    after = traj.time >= start - 1e-9
    t = traj.time[after] - traj.time[after][0]
    out = np.full(len(traj), np.nan)
    for k in range(len(traj)):
        z = traj.z[k, after]
        final = traj.metrics.final_value[k] - z[0]
        if final != 0:
            info = control.step_info(z - z[0], T=t, yfinal=final, SettlingTimeThreshold=0.02)
            out[k] = info["SettlingTime"]
    return out


def step_responses(rig, name: str, plan: Plan) -> StepResponses:
    """Figs. 10a (``pd``), 10b (``mpd``), 11 (``tdc``): steps to each of ``plan.step_setpoints``."""
    sp = np.asarray(plan.step_setpoints)
    sc = Scenario(duration=plan.step_duration, setpoint=sp)
    traj = run(rig, name, sc, specs=plan.specs, design_rig=plan.design_rig,
               fixed=plan.fixed)
    t0 = step_time(rig)
    return StepResponses(name, sp, traj, plan.hold.held(traj, t0), step_info_settling(traj, t0))


@dataclass(frozen=True)
class Sweep:
    """The operating-range sweep of one controller.

    Attributes
    ----------
    controller : str
    setpoints : ndarray, shape (n,)
        m.
    outcome : ndarray of str, shape (n,)
    stable : ndarray of bool, shape (n,)
        Levitating and steady (:meth:`HoldRule.stable`).
    tracking_error : ndarray, shape (n,)
        The largest |z - r| over the hold rule's window, m.
    final_value : ndarray, shape (n,)
        Mean true position over the last 0.2 s, m.
    band : float
        The hold rule's tracking band, m.
    anchor : float
        The design point the range is anchored at, m (:attr:`Plan.anchor`).
    """

    controller: str
    setpoints: np.ndarray
    outcome: np.ndarray
    stable: np.ndarray
    tracking_error: np.ndarray
    final_value: np.ndarray
    band: float
    anchor: float = ANCHOR

    def held_at(self, band: float | None) -> np.ndarray:
        """Which set-points are held with tracking band ``band`` m, (n,) bool; ``None``:
        the stability rule alone."""
        if band is None:
            return self.stable.copy()
        return self.stable & (self.tracking_error <= band)

    def range_at(self, band: float | None) -> OperatingRange:
        """The operating range with tracking band ``band`` m (``None``: stable range)."""
        return operating_range(self.setpoints, self.held_at(band), self.anchor)

    @property
    def held(self) -> np.ndarray:
        """Held with the hold rule's band, (n,) bool."""
        return self.held_at(self.band)

    @property
    def range(self) -> OperatingRange:
        """The operating range: the hold rule's band."""
        return self.range_at(self.band)

    @property
    def stable_range(self) -> OperatingRange:
        """The stable range: the stability rule alone."""
        return self.range_at(None)

    @property
    def steady_state_error(self) -> np.ndarray:
        """Set-point minus final position, m, (n,)."""
        return self.setpoints - self.final_value

    def to_dict(self) -> dict:
        """claims.json's ``operating_range_mm[controller]``.

        The range (:meth:`OperatingRange.to_dict`), the true final position of each swept
        set-point (``final_mm``, in ``swept_mm``'s order) and its outcome, the stable range
        and the range under each of :data:`REPORT_BANDS`, as text.
        """
        return {
            **self.range.to_dict(),
            "final_mm": [round(float(x) / MM, 6) for x in self.final_value],
            "outcome": [str(o) for o in self.outcome],
            "stable_range": self.stable_range.describe(),
            "by_band_mm": {f"{b / MM:g}": self.range_at(b).describe() for b in REPORT_BANDS},
        }


def sweep(rig, name: str, plan: Plan) -> Sweep:
    """The operating range of ``name``: one batch over ``plan.sweep_setpoints``."""
    sp = np.asarray(plan.sweep_setpoints)
    sc = Scenario(duration=plan.step_duration, setpoint=sp)
    traj = run(rig, name, sc, every=10, specs=plan.specs, design_rig=plan.design_rig,
               fixed=plan.fixed)
    t0 = step_time(rig)
    return Sweep(
        name,
        sp,
        traj.outcome.copy(),
        plan.hold.stable(traj, t0),
        plan.hold.tracking_error(traj, t0),
        traj.metrics.final_value.copy(),
        plan.hold.band,
        plan.anchor,
    )


@dataclass(frozen=True)
class DisturbanceRun:
    """Fig. 12: one controller after one disturbance.

    Attributes
    ----------
    controller : str
    kind : str
        ``"spike"`` (the paper's reading) or ``"impulse"``.
    traj : Trajectory
        One run.
    recovery : Recovery
        How it came back (:func:`recovery`).
    """

    controller: str
    kind: str
    traj: Any
    recovery: Recovery


def window_mean(traj, channel: str, t0: float, t1: float) -> np.ndarray:
    """Mean of a channel over ``t0 <= t < t1`` for each run, (n,)."""
    sel = (traj.time >= t0 - 1e-9) & (traj.time < t1 - 1e-9)
    return getattr(traj, channel)[:, sel].mean(axis=1)


#: The window before an event whose mean position is the position to come back to, s.
BEFORE_WINDOW = 0.5


def recovery(traj, event_time: float, window: float, stops: tuple[float, float]) -> Recovery:
    """How run 0 of ``traj`` came back to its position before ``event_time``.

    The position to come back to is the mean true position over the
    :data:`BEFORE_WINDOW` s before the event; ``deviation`` is the largest |z - that|
    over the last ``window`` s of the run; ``iae`` the integral of |z - that| from the
    event to the end, m s; ``aloft`` whether, over that window before, z stayed strictly
    between ``stops`` = (z_min, z_max), m.
    """
    t, z = traj.time, traj.z[0]
    pre = (t >= event_time - BEFORE_WINDOW - 1e-9) & (t < event_time - 1e-9)
    before = float(z[pre].mean())
    end = t >= t[-1] - window - 1e-9
    after = t >= event_time - 1e-9
    return Recovery(
        str(traj.outcome[0]),
        float(np.max(np.abs(z[end] - before))),
        float(np.sum(np.abs(z[after] - before)) * (t[1] - t[0])),
        bool(np.all((z[pre] > stops[0]) & (z[pre] < stops[1]))),
    )


def disturbance_run(rig, name: str, plan: Plan, kind: str = "spike") -> DisturbanceRun:
    """Fig. 12: the paper's one-sample spike on the measurement, or a force impulse.

    Parameters
    ----------
    rig : Rig
    name : str
        One of :data:`ALL_CONTROLLERS`.
    plan : Plan
    kind : {"spike", "impulse"}
        ``spike``: ``plan.spike`` m added to the measured position for one sample at
        ``plan.event_time`` (the paper's reading). ``impulse``: ``plan.force_impulse``
        N s on the magnet over one sample.
    """
    events = {
        "spike": {"spikes": ((plan.event_time, plan.spike),)},
        "impulse": {"force_impulses": ((plan.event_time, plan.force_impulse),)},
    }[kind]
    sc = Scenario(duration=plan.event_duration, setpoint=plan.event_setpoint, **events)
    traj = run(rig, name, sc, specs=plan.specs, design_rig=plan.design_rig,
               fixed=plan.fixed)
    stops = (rig.stops.z_min, rig.stops.z_max)
    rec = recovery(traj, plan.event_time, plan.recovery_window, stops)
    return DisturbanceRun(name, kind, traj, rec)


@dataclass(frozen=True)
class LoadRun:
    """Fig. 13: one controller carrying the added mass.

    Attributes
    ----------
    controller : str
    kind : str
        ``"start"`` (carried from the start) or ``"step"`` (added at the event time).
    traj : Trajectory
        ``start``: two runs, without and with the mass. ``step``: one run.
    load : Load
        ``levitating``: the loaded run's outcome; ``shift``: how far the mass moved the
        steady position, m (loaded final position minus the unloaded one: the other run
        for ``start``, the window before the step for ``step``); ``tracking_error``: the
        loaded run's mean |x_m - z| (|r - z| without a reference model) over the plan's
        recovery window, m; ``baseline``: the unloaded reference levitated (the other
        run's outcome, or off both stops over the window before the step).
    """

    controller: str
    kind: str
    traj: Any
    load: Load


def load_run(rig, name: str, plan: Plan, kind: str = "start") -> LoadRun:
    """Fig. 13: ``plan.added_mass`` from the start (``start``) or from the event time (``step``)."""
    common = {"duration": plan.event_duration, "setpoint": plan.event_setpoint}
    if kind == "start":
        sc = Scenario(added_mass=np.array([0.0, plan.added_mass]), **common)
    else:
        sc = Scenario(mass_steps=((plan.event_time, plan.added_mass),), **common)
    traj = run(rig, name, sc, specs=plan.specs, design_rig=plan.design_rig,
               fixed=plan.fixed)
    t1 = traj.time[-1] + 1e-6
    t0 = t1 - plan.recovery_window
    z_end = window_mean(traj, "z", t0, t1)
    if kind == "start":
        unloaded = z_end[0]
        baseline = bool(traj.outcome[0] == "levitating")
    else:
        pre = (traj.time >= plan.event_time - BEFORE_WINDOW - 1e-9) & (
            traj.time < plan.event_time - 1e-9
        )
        unloaded = float(traj.z[0, pre].mean())
        stops = (rig.stops.z_min, rig.stops.z_max)
        baseline = bool(np.all((traj.z[0, pre] > stops[0]) & (traj.z[0, pre] < stops[1])))
    ref = "xm" if "xm" in traj.channels else "r"
    err = window_mean(traj, ref, t0, t1) - z_end
    load = Load(
        bool(traj.outcome[-1] == "levitating"),
        float(z_end[-1] - unloaded),
        float(abs(err[-1])),
        baseline,
    )
    return LoadRun(name, kind, traj, load)


#: The spans of section 2's force maps, m (those of ``section2.force_map``'s default grid),
#: used when a plan asks for a coarser grid.
MAP_SPAN_X = (-30e-3, 30e-3)
MAP_SPAN_Z = (-35e-3, 35e-3)


def section2_data(rig, current: float = 0.5, map_grid: tuple[int, int] | None = None) -> dict:
    """Section 2's figures as data, from :mod:`maglevkit.experiments.section2`.

    Keys are the figures' file stems (those of ``maglev forces``): ``fig2a_levitation``,
    ``fig2b_stabilizing``, ``fig3_map_z_moment``, ``fig4_map_x_moment`` and
    ``fig5_theory_vs_eq3`` (eq. 2 on the axis against ``rig``'s eq. 3), at ``current`` A
    (the paper's 0.5 A). ``map_grid`` = (points in x, points in z) gives the maps a
    coarser grid over :data:`MAP_SPAN_X`, :data:`MAP_SPAN_Z`; ``None``: section 2's own.
    """
    grid = {}
    if map_grid is not None:
        grid = {
            "x": np.linspace(*MAP_SPAN_X, map_grid[0]),
            "z": np.linspace(*MAP_SPAN_Z, map_grid[1]),
        }
    return {
        "fig2a_levitation": section2.fig2a_levitation(current),
        "fig2b_stabilizing": section2.fig2b_stabilizing(current),
        "fig3_map_z_moment": section2.fig3_map(current, **grid),
        "fig4_map_x_moment": section2.fig4_map(current, **grid),
        "fig5_theory_vs_eq3": section2.fig5_comparison(current, rig=rig),
    }


# --------------------------------------------------------------------------------------
# Everything, and the claims
# --------------------------------------------------------------------------------------


#: The controllers of Figs. 12-13: the paper compares TDC with the modified PD.
EVENT_CONTROLLERS: tuple[str, ...] = ("tdc", "mpd", *TDC_VARIANTS[1:])


def range_claims(sweeps: dict[str, Sweep]) -> tuple:
    """Claims 1b and 2 (``pd-range``, ``mpd-range``) judged on the sweeps.

    ``pd-range`` uses PD's operating range (the tracking band) and its stable set-points.
    ``mpd-range`` uses the modified PD's stable range ("stable over 1.4 mm"), and the growth
    of its steady-state error over its stable set-points from the design point
    (:attr:`Sweep.anchor`) up, the range of the paper's Fig. 10b.
    """
    pd, mpd = sweeps["pd"], sweeps["mpd"]
    block = mpd.stable_range
    up = mpd.stable & (mpd.setpoints >= mpd.anchor - 1e-12)
    if not block.empty:
        up &= mpd.setpoints <= block.high + 1e-12
    return (
        C.pd_range(pd.range, pd.stable),
        C.mpd_range(block, mpd.setpoints[up], mpd.steady_state_error[up]),
    )


def tdc_claims(
    tdc: str,
    sweeps: dict[str, Sweep],
    disturbances: dict[tuple[str, str], DisturbanceRun],
    loads: dict[tuple[str, str], LoadRun],
    plan: Plan,
) -> tuple:
    """The claims about TDC (``tdc-range``, ``disturbance``, ``added-mass``) for variant ``tdc``.

    ``disturbance`` uses the paper's spike; ``added-mass`` both load cases. Each claim is
    labelled with the reading of eq. (20) the variant implements (:data:`TDC_READINGS`), or
    with the variant's name for the appendix's ``tdc-fd``.
    """
    reading = {"reading": TDC_READINGS.get(tdc, LABELS[tdc]), "controller": tdc}
    cases = {
        "from the start": (loads["mpd", "start"].load, loads[tdc, "start"].load),
        f"step at {plan.event_time:g} s": (loads["mpd", "step"].load, loads[tdc, "step"].load),
    }
    return (
        C.tdc_range(sweeps[tdc].range, sweeps["pd"].range, **reading),
        C.disturbance(
            disturbances[tdc, "spike"].recovery, disturbances["mpd", "spike"].recovery, **reading
        ),
        C.added_mass(cases, **reading),
    )


def simulated_claims(
    steps: dict[str, StepResponses],
    sweeps: dict[str, Sweep],
    disturbances: dict[tuple[str, str], DisturbanceRun],
    loads: dict[tuple[str, str], LoadRun],
    plan: Plan,
) -> tuple:
    """The claims about the closed loop, judged on the experiments' data.

    ``pd-settling`` uses PD's step to the design point (:attr:`Plan.anchor`, or the step
    set-point nearest it); ``pd-range`` and ``mpd-range`` :func:`range_claims`; the three
    TDC claims :func:`tdc_claims` once per reading of :data:`TDC_READINGS`, side by side
    (claim by claim, the readings in order). Needs ``steps["pd"]``, the sweeps of ``pd``,
    ``mpd`` and the readings' controllers, and their and ``mpd``'s spike and load runs.
    """
    pd = steps["pd"]
    k = int(np.argmin(np.abs(pd.setpoints - plan.anchor)))
    ts = float(pd.traj.metrics.settling_time[k])
    per_reading = [tdc_claims(name, sweeps, disturbances, loads, plan) for name in TDC_READINGS]
    return (
        C.pd_settling(ts, float(pd.setpoints[k]), bool(pd.held[k])),
        *range_claims(sweeps),
        *(claims[j] for j in range(3) for claims in per_reading),
    )


def readings_summary(claims) -> dict:
    """Per reading of :data:`TDC_READINGS`: whether its TDC claims are consistent with the
    paper's Figs. 11 and 13, and the reading the evidence favours (``None``: neither).

    ``claims`` is the output of :func:`simulated_claims`.
    """
    consistent = {
        name: C.consistent_with_figures([x for x in claims if x.controller == name])
        for name in TDC_READINGS
    }
    return {"consistent": consistent, "favoured": C.favoured_reading(consistent)}


def events(rig, names, plan: Plan, kinds=("spike", "impulse")) -> tuple[dict, dict]:
    """Figs. 12-13 for controllers ``names``: disturbance runs of ``kinds``, both loads.

    Returns
    -------
    (disturbances, loads) : dict of (name, kind) to DisturbanceRun, and to LoadRun
    """
    disturbances = {(n, k): disturbance_run(rig, n, plan, k) for n in names for k in kinds}
    loads = {(n, k): load_run(rig, n, plan, k) for n in names for k in ("start", "step")}
    return disturbances, loads
