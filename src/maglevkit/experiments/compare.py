"""``maglev compare``'s battery: every controller through the same tests on the same rig.

Each controller is designed once on the nominal rig (:func:`maglevkit.experiments.paper
.full_design`, from the stated specifications) and run, unchanged, on the true plant and
on each model error; every test is one engine batch call (:class:`~maglevkit.experiments
.runner.Batch`), so a :class:`~maglevkit.experiments.runner.Runner` can send them to a
Dask cluster. The tests (:data:`COLUMNS`, each with the direction that is better):

- the operating range under the hold rule (:class:`~maglevkit.experiments.paper.HoldRule`,
  the +-0.1 mm tracking band) over the sweep's set-points, anchored at the rig's design
  point (``design_z0``, 1 mm on the paper's rig; ``--z0``);
- the worst settling time, overshoot and |steady-state error| of the steps to 1, 1.5, 2 mm
  (runs of the same sweep);
- at the events' set-point (1.5 mm): the force impulse and the 3 mm one-sample measurement
  spike (the largest deviation after it, if the magnet is caught: levitating, and back
  within the hold rule's steady band of where it was), the paper's +2.2 g
  (|steady-state error|) and a mass sweep (the largest added mass held from 0 g up);
- the operating range under model error: plant mass -30 % and +30 %, coil resistance
  +30 %, and the eq. (2) plant (the theoretical force law), the controllers designed on
  the nominal rig;
- sensor noise x10 (the rms error over the last second at 1.5 mm) and one more sample of
  delay (the settling time at 1.5 mm);
- the peak and rms coil current of the step to 1.5 mm.

Robustness maps per controller (:class:`Map`): the hold rule's tracking error over
set-point x plant-mass error; the settling time over sensor-noise factor x delay samples;
the region of attraction, the starts (position x velocity at the control start, set-point
1.5 mm) from which the magnet is caught (levitating and stable).

The numbers above are the paper rig's; :meth:`Battery.for_rig` maps them to another rig
as ``maglev reproduce --rig`` maps its plan (:class:`~maglevkit.plant.rigmap.RigMap`):
``maglev compare --rig`` runs the mapped battery.

A result is a value or ``None`` (the test failed: the magnet was not caught, or the range
is empty); JSON holds the values in the columns' units.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from maglevkit.errors import MaglevError
from maglevkit.experiments.claims import operating_range
from maglevkit.experiments.paper import CHOICES, HoldRule, full_design, step_time
from maglevkit.experiments.runner import Batch, Runner
from maglevkit.plant import Rig
from maglevkit.plant.rigmap import RigMap
from maglevkit.sim import Scenario
from maglevkit.units import MM


@dataclass(frozen=True)
class Column:
    """One test of the leaderboard: key (JSON), header (the paper's battery's;
    :meth:`Battery.headers` names another battery's values), unit, whether more is better."""

    key: str
    header: str
    unit: str
    higher_is_better: bool


COLUMNS: tuple[Column, ...] = (
    Column("range_mm", "range", "mm", True),
    Column("settling_s", "settling (worst of 1/1.5/2 mm)", "s", False),
    Column("overshoot_pct", "overshoot (worst)", "%", False),
    Column("sse_um", "|e_ss| (worst)", "um", False),
    Column("impulse_mm", "force impulse: deviation", "mm", False),
    Column("spike_mm", "3 mm spike: deviation", "mm", False),
    Column("load_um", "+2.2 g: |e_ss|", "um", False),
    Column("max_load_g", "mass sweep: most held", "g", True),
    Column("range_mass_minus_mm", "range, mass -30 %", "mm", True),
    Column("range_mass_plus_mm", "range, mass +30 %", "mm", True),
    Column("range_r_plus_mm", "range, R +30 %", "mm", True),
    Column("range_eq2_mm", "range, eq. (2) plant", "mm", True),
    Column("noise_rms_um", "noise x10: rms error", "um", False),
    Column("delay_settling_s", "+1 sample delay: settling", "s", False),
    Column("peak_current_a", "peak current", "A", False),
    Column("rms_current_a", "rms current", "A", False),
)


def _grid(lo: float, hi: float, step: float) -> tuple[float, ...]:
    n = int(round((hi - lo) / step)) + 1
    return tuple(round(lo + k * step, 12) for k in range(n))


@dataclass(frozen=True)
class Battery:
    """The sizes of the battery; :meth:`quick` is ``--quick``'s.

    Parameters
    ----------
    sweep : tuple of float
        Set-points of the range sweeps, m (they include :attr:`steps`).
    steps : tuple of float
        The set-points of the step columns (settling, overshoot, |e_ss|), m; the second's
        run gives the current columns.
    step_duration, event_duration : float
        Run lengths, s.
    event_time : float
        When the impulse, the spike and the mass step happen, s.
    setpoint : float
        The events' set-point, m.
    impulse, spike, added_mass : float
        N s (downward), m, kg.
    mass_sweep : tuple of float
        Added masses of the mass sweep, kg.
    map_setpoints, map_mass_errors : tuple of float
        The range map's axes: m, and the plant mass's relative error.
    map_noise, map_delays : tuple
        The settling map's axes: sensor-noise factors, extra delay samples.
    roa_positions, roa_velocities : tuple of float
        The region of attraction's axes: m, m/s.
    hold : HoldRule
    """

    sweep: tuple[float, ...] = field(default_factory=lambda: tuple(
        s * MM for s in _grid(0.6, 2.6, 0.1)))
    steps: tuple[float, ...] = (1.0e-3, 1.5e-3, 2.0e-3)
    step_duration: float = 4.0
    event_duration: float = 6.0
    event_time: float = 3.0
    setpoint: float = 1.5e-3
    impulse: float = -0.5e-3
    spike: float = 3.0e-3
    added_mass: float = 2.2e-3
    mass_sweep: tuple[float, ...] = field(default_factory=lambda: tuple(
        g * 1e-3 for g in _grid(0.0, 10.0, 1.0)))
    map_setpoints: tuple[float, ...] = field(default_factory=lambda: tuple(
        s * MM for s in _grid(0.6, 2.6, 0.2)))
    map_mass_errors: tuple[float, ...] = (-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3)
    map_noise: tuple[float, ...] = (1.0, 3.0, 10.0, 30.0)
    map_delays: tuple[int, ...] = (0, 1, 2)
    roa_positions: tuple[float, ...] = field(default_factory=lambda: tuple(
        s * MM for s in _grid(0.0, 4.5, 0.5)))
    roa_velocities: tuple[float, ...] = _grid(-0.2, 0.2, 0.05)
    hold: HoldRule = field(default_factory=HoldRule)

    @classmethod
    def quick(cls) -> Battery:
        """A battery of about a sixth of the runs, with shorter runs (``--quick``)."""
        return cls(
            sweep=tuple(s * MM for s in _grid(0.6, 2.6, 0.2)),
            step_duration=3.0,
            event_duration=4.0,
            event_time=2.5,
            mass_sweep=tuple(g * 1e-3 for g in _grid(0.0, 8.0, 2.0)),
            map_setpoints=tuple(s * MM for s in _grid(0.6, 2.6, 0.5)),
            map_mass_errors=(-0.3, 0.0, 0.3),
            map_noise=(1.0, 10.0),
            map_delays=(0, 1),
            roa_positions=tuple(s * MM for s in _grid(0.0, 4.0, 1.0)),
            roa_velocities=_grid(-0.2, 0.2, 0.1),
            hold=HoldRule(settle=1.5),
        )

    def headers(self) -> dict[str, str]:
        """Each column's header (:data:`COLUMNS`, by key), naming this battery's own step
        set-points, spike and added mass: the paper's battery gives the columns' headers,
        a mapped one (:meth:`for_rig`) its mapped values."""
        steps = "/".join(f"{s * 1e3:.4g}" for s in self.steps)
        named = {
            "settling_s": f"settling (worst of {steps} mm)",
            "spike_mm": f"{self.spike * 1e3:.4g} mm spike: deviation",
            "load_um": f"+{self.added_mass * 1e3:.3g} g: |e_ss|",
        }
        return {c.key: named.get(c.key, c.header) for c in COLUMNS}

    def for_rig(self, rig: Any) -> Battery:
        """This battery, made for the paper's rig, mapped to ``rig`` by
        :class:`~maglevkit.plant.rigmap.RigMap` (as
        :meth:`~maglevkit.experiments.paper.Plan.for_rig` maps ``maglev reproduce``'s plan):
        the sweeps, the step and event set-points and the starts of the region of
        attraction about the rig's ``design_z0``; the spike, the starting velocities and
        the hold rule's bands by its scale; the added masses by the mass ratio, the
        impulse by both. Times, relative mass errors, noise factors and delays are kept;
        the paper's rig maps to this battery unchanged."""
        m = RigMap.to(rig)
        if m.identity:
            return self
        return replace(
            self,
            sweep=m.sweep(self.sweep),
            steps=m.positions(self.steps),
            setpoint=m.position(self.setpoint),
            impulse=m.impulse(self.impulse),
            spike=m.length(self.spike),
            added_mass=m.mass(self.added_mass),
            mass_sweep=tuple(m.mass(x) for x in self.mass_sweep),
            map_setpoints=m.sweep(self.map_setpoints),
            roa_positions=m.positions(self.roa_positions),
            roa_velocities=tuple(m.length(v) for v in self.roa_velocities),
            hold=m.hold(self.hold),
        )


@dataclass(frozen=True)
class Map:
    """A robustness map: ``values[i, j]`` at ``(y[i], x[j])``; NaN where the test failed."""

    name: str
    title: str
    x_label: str
    x_unit: str
    x: np.ndarray
    y_label: str
    y_unit: str
    y: np.ndarray
    value_label: str
    value_unit: str
    values: np.ndarray

    def to_dict(self) -> dict:
        """The map for JSON (NaN as ``None``)."""
        return {
            "title": self.title,
            "x": {"label": self.x_label, "unit": self.x_unit, "values": _list(self.x)},
            "y": {"label": self.y_label, "unit": self.y_unit, "values": _list(self.y)},
            "value": {"label": self.value_label, "unit": self.value_unit},
            "values": [_list(row) for row in self.values],
        }


def _list(a: np.ndarray) -> list:
    return [None if not np.isfinite(v) else float(v) for v in np.asarray(a, dtype=float)]


@dataclass(frozen=True)
class Result:
    """The battery's result: per controller its row (key -> value or None) and its maps."""

    controllers: tuple[str, ...]
    rows: dict[str, dict[str, float | None]]
    ranges: dict[str, dict[str, str]]
    maps: dict[str, dict[str, Map]]
    battery: Battery
    run_samples: int

    def best(self) -> dict[str, list[str]]:
        """Per column the controllers with its best value (ties all marked)."""
        out = {}
        for c in COLUMNS:
            values = {n: self.rows[n][c.key] for n in self.controllers
                      if self.rows[n][c.key] is not None}
            if not values:
                out[c.key] = []
                continue
            top = max(values.values()) if c.higher_is_better else min(values.values())
            out[c.key] = [n for n, v in values.items() if v == top]
        return out

    def to_dict(self) -> dict:
        """The JSON of ``maglev compare --json`` and ``leaderboard.json``."""
        headers = self.battery.headers()
        return {
            "columns": [{"key": c.key, "header": headers[c.key], "unit": c.unit,
                         "better": "higher" if c.higher_is_better else "lower"}
                        for c in COLUMNS],
            "controllers": list(self.controllers),
            "rows": self.rows,
            "ranges": self.ranges,
            "best": self.best(),
            "hold_rule": self.battery.hold.describe(),
            "run_samples": self.run_samples,
            "maps": {n: {k: m.to_dict() for k, m in maps.items()} for n, maps in self.maps.items()},
        }


def _round(x: float, digits: int = 6) -> float | None:
    return None if x is None or not np.isfinite(x) else float(round(float(x), digits))


def _plants(plant: Any) -> dict[str, Any]:
    """The true plant and its model errors, by test key."""
    theoretical = plant.with_(**{"force.law": "theoretical"})
    return {
        "nominal": plant,
        "mass_minus": plant.with_(mass=plant.mass * 0.7),
        "mass_plus": plant.with_(mass=plant.mass * 1.3),
        "r_plus": plant.with_(**{"coil.resistance": plant.coil.resistance * 1.3}),
        "eq2": theoretical,
        "noise": plant.with_(**{"sensor.noise_std": plant.sensor.noise_std * 10.0}),
        "delay": plant.with_(delay_samples=plant.delay_samples + 1),
    }


def _batches(controller: Any, nominal: Any, plant: Any, b: Battery) -> dict:
    """Every batch of one controller, by what it measures."""
    t0 = step_time(plant)
    plants = _plants(plant)
    sweep = Scenario(duration=b.step_duration, setpoint=np.asarray(b.sweep))
    one = Scenario(duration=b.step_duration, setpoint=b.setpoint)
    event = {"duration": b.event_duration, "setpoint": b.setpoint}

    def batch(rig, scenario, event_time=None):
        return Batch(controller, rig, nominal, scenario, t0, b.hold, event_time)

    out = {f"range_{k}": batch(plants[k], sweep)
           for k in ("nominal", "mass_minus", "mass_plus", "r_plus", "eq2")}
    out["impulse"] = batch(plant, Scenario(**event, force_impulses=((b.event_time, b.impulse),)),
                           b.event_time)
    out["spike"] = batch(plant, Scenario(**event, spikes=((b.event_time, b.spike),)),
                         b.event_time)
    out["load"] = batch(plant, Scenario(**event, added_mass=b.added_mass))
    out["mass_sweep"] = batch(plant, Scenario(**event, added_mass=np.asarray(b.mass_sweep)))
    out["noise"] = batch(plants["noise"], one)
    out["delay"] = batch(plants["delay"], one)
    map_sweep = Scenario(duration=b.step_duration, setpoint=np.asarray(b.map_setpoints))
    for k, err in enumerate(b.map_mass_errors):
        out[f"map_range_{k}"] = batch(plant.with_(mass=plant.mass * (1.0 + err)), map_sweep)
    for j, factor in enumerate(b.map_noise):
        for k, delay in enumerate(b.map_delays):
            rig = plant.with_(**{"sensor.noise_std": plant.sensor.noise_std * factor},
                              delay_samples=plant.delay_samples + delay)
            out[f"map_settling_{j}_{k}"] = batch(rig, one)
    zz, vv = np.meshgrid(b.roa_positions, b.roa_velocities)
    catch = plant.with_(control_start=0.0)
    roa = Scenario(duration=b.step_duration, setpoint=b.setpoint,
                   start_position=zz.ravel(), start_velocity=vv.ravel())
    out["roa"] = Batch(controller, catch, nominal, roa, 0.0, b.hold)
    return out


def _range(s: dict, setpoints: Sequence[float], anchor: float) -> tuple[float | None, str]:
    """The hold rule's range width, mm (None: empty), and its text with the stable range's
    (the stability rule alone: where the law levitates steadily, however far off r)."""
    sp = np.asarray(setpoints)
    r = operating_range(sp, s["held"], anchor)
    width = None if r.empty else _round((r.high - r.low) / MM, 3)
    stable = operating_range(sp, s["stable"], anchor)
    return width, f"{r.describe()} (stable: {stable.describe()})"


def _row(s: dict, b: Battery, anchor: float) -> tuple[dict, dict]:
    """The leaderboard row and the ranges' descriptions from one controller's summaries
    (the ranges anchored at the design point ``anchor``, m)."""
    row, ranges = {}, {}
    for key, col in (("nominal", "range_mm"), ("mass_minus", "range_mass_minus_mm"),
                     ("mass_plus", "range_mass_plus_mm"), ("r_plus", "range_r_plus_mm"),
                     ("eq2", "range_eq2_mm")):
        row[col], ranges[col] = _range(s[f"range_{key}"], b.sweep, anchor)
    sweep = s["range_nominal"]
    sp = np.asarray(b.sweep)
    steps = [int(np.argmin(np.abs(sp - x))) for x in b.steps]
    ok = all(sweep["outcome"][k] == "levitating" for k in steps)
    row["settling_s"] = _round(max(sweep["settling_time"][k] for k in steps), 4) if ok else None
    row["overshoot_pct"] = _round(max(sweep["overshoot"][k] for k in steps), 2) if ok else None
    worst = max(abs(sweep["steady_state_error"][k]) for k in steps)
    row["sse_um"] = _round(worst / 1e-6, 2) if ok else None
    for key in ("impulse", "spike"):
        e = s[key]
        back = abs(e["final_value"][0] - e["before"][0]) <= b.hold.steady_band
        caught = e["outcome"][0] == "levitating" and back
        row[f"{key}_mm"] = _round(e["deviation"][0] / MM, 4) if caught else None
    load = s["load"]
    caught = load["outcome"][0] == "levitating"
    row["load_um"] = _round(abs(load["steady_state_error"][0]) / 1e-6, 2) if caught else None
    held = s["mass_sweep"]["held"]
    n_held = len(held) if held.all() else int(np.argmin(held))
    row["max_load_g"] = _round(b.mass_sweep[n_held - 1] / 1e-3, 3) if n_held else None
    noise = s["noise"]
    row["noise_rms_um"] = (_round(noise["rms_error"][0] / 1e-6, 2)
                           if noise["outcome"][0] == "levitating" else None)
    delay = s["delay"]
    row["delay_settling_s"] = (_round(delay["settling_time"][0], 4)
                               if delay["outcome"][0] == "levitating" else None)
    k = steps[1]
    up = sweep["outcome"][k] == "levitating"  # a lost magnet's current is no figure
    row["peak_current_a"] = _round(sweep["peak_current"][k], 4) if up else None
    row["rms_current_a"] = _round(sweep["rms_current"][k], 4) if up else None
    return row, ranges


def _maps(s: dict, b: Battery) -> dict[str, Map]:
    range_map = np.array([
        np.where(s[f"map_range_{k}"]["stable"], s[f"map_range_{k}"]["tracking_error"] / MM,
                 np.nan)
        for k in range(len(b.map_mass_errors))
    ])
    settling = np.array([
        [s[f"map_settling_{j}_{k}"]["settling_time"][0]
         if s[f"map_settling_{j}_{k}"]["outcome"][0] == "levitating" else np.nan
         for k in range(len(b.map_delays))]
        for j in range(len(b.map_noise))
    ])
    roa = s["roa"]
    caught = ((roa["outcome"] == "levitating") & roa["stable"]).astype(float)
    shape = (len(b.roa_velocities), len(b.roa_positions))
    return {
        "range": Map("range", "tracking error (hold rule's window), blank: not stable",
                     "set-point", "mm", np.asarray(b.map_setpoints) / MM, "plant mass error",
                     "%", 100.0 * np.asarray(b.map_mass_errors), "max |z - r|", "mm",
                     range_map),
        "settling": Map("settling", f"settling time at {b.setpoint / MM:g} mm, blank: not "
                        "levitating",
                        "extra delay", "samples", np.asarray(b.map_delays, dtype=float),
                        "sensor noise", "x", np.asarray(b.map_noise), "settling time", "s",
                        np.where(np.isfinite(settling), settling, np.nan)),
        "attraction": Map("attraction", "region of attraction: 1 caught, 0 not",
                          "start position", "mm", np.asarray(b.roa_positions) / MM,
                          "start velocity", "m/s", np.asarray(b.roa_velocities),
                          "caught", "1", caught.reshape(shape)),
    }


def jobs(
    names: Sequence[str] | None = None,
    nominal: Any = None,
    plant: Any = None,
    battery: Battery | None = None,
    specs: Any = None,
) -> list[tuple[str, str, Batch]]:
    """The battery's engine batch calls, ``(controller, test key, batch)`` in order (the
    parameters are :func:`compare`'s).

    Raises
    ------
    MaglevError
        For an unknown name or one the rig cannot take.
    """
    names = tuple(CHOICES if names is None else names)
    for n in names:
        if n not in CHOICES:
            raise MaglevError(f"--controllers must name some of {', '.join(CHOICES)}; got {n!r}")
    nominal = Rig.paper() if nominal is None else nominal
    plant = nominal if plant is None else plant.check_plant_of(nominal)
    battery = Battery() if battery is None else battery
    design = full_design(nominal, specs)
    for n in names:
        if n in design.unavailable:
            raise MaglevError(f"--controllers {n}: {design.unavailable[n]}")
    return [(n, key, b) for n in names
            for key, b in _batches(design.loops[n].controller, nominal, plant, battery).items()]


def compare(
    names: Sequence[str] | None = None,
    nominal: Any = None,
    plant: Any = None,
    battery: Battery | None = None,
    runner: Runner | None = None,
    specs: Any = None,
) -> Result:
    """Run the battery (module docstring) for controllers ``names`` (default all of
    :data:`~maglevkit.experiments.paper.CHOICES`).

    Parameters
    ----------
    names : sequence of str, optional
    nominal : Rig, optional
        The rig the controllers are designed on; default the paper's.
    plant : Rig, optional
        The true plant; default ``nominal``.
    battery : Battery, optional
        Default :class:`Battery()`.
    runner : Runner, optional
        Where the batches run; default in process.
    specs : Specs, optional

    Raises
    ------
    MaglevError
        For an unknown name or one the rig cannot take.
    """
    names = tuple(CHOICES if names is None else names)
    nominal = Rig.paper() if nominal is None else nominal
    battery = Battery() if battery is None else battery
    runner = Runner() if runner is None else runner
    work = jobs(names, nominal, plant, battery, specs)
    summaries = runner.map([b for _, _, b in work])
    per: dict[str, dict] = {n: {} for n in names}
    for (n, key, _), s in zip(work, summaries, strict=True):
        per[n][key] = s
    rows, ranges, maps = {}, {}, {}
    for n in names:
        rows[n], ranges[n] = _row(per[n], battery, nominal.design_z0)
        maps[n] = _maps(per[n], battery)
    return Result(names, rows, ranges, maps, battery, sum(b.run_samples for _, _, b in work))
