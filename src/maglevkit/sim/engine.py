"""The sampled-data engine: a discrete controller in closed loop with the continuous plant.

At each sample ``t_j = j Ts`` of run k the engine, in one compiled loop:

1. reads ``y_j = measure(sp, z, i, noise_kj, u_j-1) + spike_kj`` (sensor, A/D, calibration,
   with the last command for the calibration's feedthrough compensation);
2. computes ``u_j = kernel(p_k, s_k, y_j, r_kj)`` from the control start on (0 A before);
3. applies the command of ``rig.delay_samples`` samples ago, ``q = actuate(ap, u_{j-d})``,
   and holds it over ``[t_j, t_j+1)`` (zero-order hold); with a current source ``i = q``;
4. integrates ``derivs`` with ``substeps`` classical RK4 steps of ``Ts / substeps``, with
   the external force and the added mass of that interval, and after each step applies
   the stops: ``z`` is clamped to ``[z_min, z_max]`` and a velocity into the stop is
   zeroed. Resting on the support before lift-off is the normal initial state.

A run whose state becomes non-finite or leaves the divergence bounds stops integrating;
its channels then hold their last finite values. Outcomes and metrics are those of the
full-resolution samples; the loop keeps only ``z`` at every sample and sums the rest as it
goes. See ``docs/simulation.md`` for the definitions.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import types
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numba.np.unsafe.ndarray import to_fixed_tuple

from maglevkit import memory
from maglevkit.errors import MaglevError
from maglevkit.memory import BUDGET_MB
from maglevkit.plant.kernels import actuate, kind_measure, measure_many
from maglevkit.plant.vectors import ACTUATOR, HALL_SENSOR, MODE_CURRENT, PP, SENSOR_HALL, SP
from maglevkit.sim.metrics import (
    Metrics,
    add_sample,
    metric_window,
    new_sums,
    window_metrics,
    window_sums,
)
from maglevkit.sim.outcomes import classify, final_start
from maglevkit.sim.scenario import Scenario, sample_index
from maglevkit.sim.stepper import advance_runs
from maglevkit.sim.trajectory import CHANNELS, OUTCOMES, Trajectory
from maglevkit.validate import in_range, integer, positive

_Z, _Y, _V, _I, _U, _Q, _R, _XM, _VM = range(len(CHANNELS))
_N_CHANNELS = len(CHANNELS)
#: The rows of the final window's record (``Recording.tail``).
_TAIL_U, _TAIL_Q = range(2)

#: Entries of a Hall sensor's vector (the head and its block), of the actuator vector.
_HALL_LENGTH = HALL_SENSOR.stop
_ACTUATOR_LENGTH = ACTUATOR.stop

#: Bytes of all channels' samples per chunk of a batch (a batch runs in chunks of runs):
#: 88 runs of 10 s, the fastest chunk measured for the paper's batch (44 and 177 runs
#: took 5-10 % more CPU, 22 and 355 runs 20-40 % more), though the loop keeps only ``z``
#: at every sample.
CHUNK_BYTES = 64_000_000

#: Peak bytes per run and sample of :func:`simulate`, an upper bound: every channel kept
#: at every sample (72), the per-sample inputs and noise and the metrics' temporaries;
#: 74-149 measured (tracemalloc: a run alone, 50-run batches, with and without a reference
#: model), a batch keeping ``z`` and ``u`` every 10th sample 18.
BYTES_PER_SAMPLE = 160

#: Threads that run chunks of a batch at once (the compiled loop releases the GIL).
_WORKERS = os.cpu_count() or 1


@dataclass(frozen=True)
class OutcomeRules:
    """The thresholds that classify a run (definitions in ``docs/simulation.md``).

    Parameters
    ----------
    window : float
        Length of the final window over which ``fell`` and ``saturated`` are judged, s.
    saturation_fraction : float
        Fraction of the window's samples at which the amplifier output must sit at one of
        its limits for the run to count as ``saturated``, in (0, 1].
    max_speed : float
        A speed beyond this, m/s, counts as divergence.
    max_current : float
        A coil current beyond this in magnitude, A, counts as divergence.
    """

    window: float = 1.0
    saturation_fraction: float = 0.5
    max_speed: float = 100.0
    max_current: float = 1000.0

    def __post_init__(self) -> None:
        positive("window", self.window)
        in_range("saturation_fraction", self.saturation_fraction, 1e-12, 1.0)
        positive("max_speed", self.max_speed)
        positive("max_current", self.max_current)


@dataclass(frozen=True)
class Save:
    """Which samples a trajectory keeps.

    Parameters
    ----------
    channels : tuple of str, optional
        A subset of :data:`maglevkit.sim.trajectory.CHANNELS`; default: all the controller
        provides (``xm``, ``vm`` only with a reference model).
    every : int
        Keep every ``every``-th sample (decimation), >= 1.
    """

    channels: tuple[str, ...] | None = None
    every: int = 1

    def __post_init__(self) -> None:
        integer("every", self.every, minimum=1)
        if self.channels is not None:
            object.__setattr__(self, "channels", tuple(self.channels))
            for name in self.channels:
                if name not in CHANNELS:
                    raise MaglevError(
                        f"save channel must be one of {', '.join(CHANNELS)}; got {name!r}"
                    )


#: :data:`~maglevkit.sim.trajectory.OUTCOMES` as an array, indexed by outcome code.
_OUTCOME_NAMES = np.array(OUTCOMES)

#: The channels of a controller without a reference model.
_CHANNELS_NO_MODEL = tuple(c for c in CHANNELS if c not in ("xm", "vm"))

#: The defaults of :func:`simulate` (frozen, so one of each serves every call).
_RULES = OutcomeRules()
_SAVE = Save()


class PlantArgs(NamedTuple):
    """The rig as the compiled loop reads it."""

    #: The packed sensor, actuator and plant vectors.
    sp: np.ndarray
    ap: np.ndarray
    pp: np.ndarray
    #: True for a current source (``i = q`` at each sample).
    current_mode: bool
    #: The stops, m.
    z_lo: float
    z_hi: float


class ClockArgs(NamedTuple):
    """The sampling of the loop."""

    #: Sampling period, s.
    ts: float
    #: RK4 steps per sample interval.
    substeps: int
    #: First controlled sample.
    k_start: int
    #: Samples of computation delay.
    delay: int


class InputArgs(NamedTuple):
    """What happens to the runs, per sample (interval), rows shared (1, T) or per run (m, T);
    and where each run starts."""

    #: Reference, m, (1, T) or (m, T).
    ref: np.ndarray
    #: Measurement spike, m, (1, T).
    spike: np.ndarray
    #: External force, N, (1, T).
    force: np.ndarray
    #: Added mass, kg, (1, T) or (m, T).
    mass: np.ndarray
    #: Sensor noise as standard normal draws, (m, T), each run's stream in its row; the
    #: loop scales them by ``noise_std``, V, as it reads them.
    noise: np.ndarray
    noise_std: float
    #: Each run's position, m, and velocity, m/s, at t = 0, (m,).
    z0: np.ndarray
    v0: np.ndarray


class ModelSlots(NamedTuple):
    """The controller's state columns of its reference model, recorded as ``xm``, ``vm``."""

    #: Whether the controller has a reference model.
    present: bool
    #: State column of the model's position and of its velocity (0 when absent).
    x_m: int
    v_m: int


class RigArgs(NamedTuple):
    """What :func:`simulate` reads of a rig (and of its nominal rig), worked out once per
    pair (:func:`rig_args`)."""

    #: The packed vectors, the amplifier's mode and the stops, as the loop reads them.
    plant: PlantArgs
    #: Sampling period and control start, s; first controlled sample; samples of delay.
    ts: float
    control_start: float
    k_start: int
    delay: int
    #: The amplifier output's range (:attr:`~maglevkit.plant.Rig.output_range`).
    q_limits: tuple[float, float]
    #: The sensor noise's standard deviation, V.
    noise_std: float
    #: The noise-free reading of the magnet at rest on the support, m, (1,).
    rest_reading: np.ndarray


def _kept(cache: dict, size: int, sources: tuple, extra: tuple, make: Any) -> Any:
    """``make()``, kept in ``cache`` for the objects ``sources`` it is read from (by
    identity: they are frozen) and the hashable ``extra``; the oldest entries are dropped
    so that at most ``size`` remain (safe when threads share the cache: ``list`` of a dict
    is taken at once). The cache holds the sources, so their ids are not reused while kept."""
    key = (*map(id, sources), *extra)
    entry = cache.get(key)
    if entry is not None and all(a is b for a, b in zip(entry[0], sources, strict=True)):
        return entry[1]
    value = make()
    for old in list(cache)[: max(0, len(cache) - size + 1)]:
        cache.pop(old, None)
    cache[key] = (sources, value)
    return value


#: :func:`rig_args` of the last rigs simulated (:func:`_kept`).
_RIGS: dict[tuple, tuple[tuple, RigArgs]] = {}

#: How many (rig, nominal) pairs :data:`_RIGS` keeps.
_RIGS_KEPT = 8


def rig_args(rig: Any, nominal: Any = None) -> RigArgs:
    """:class:`RigArgs` of ``rig`` read through the software of ``nominal`` (default: its
    own), kept for the last :data:`_RIGS_KEPT` pairs: a rig is frozen (its groups too, and
    its curves are tuples), so what is read of it does not change. The kept vectors are
    handed to the compiled loop (which only reads them), never to a caller.

    Raises
    ------
    MaglevError
        When ``rig`` cannot be the true plant of ``nominal``, or for a bad delay.
    """
    return _kept(_RIGS, _RIGS_KEPT, (rig, nominal), (), lambda: _read_rig(rig, nominal))


def _read_rig(rig: Any, nominal: Any) -> RigArgs:
    """:func:`rig_args`, worked out."""
    if nominal is not None:
        rig.check_plant_of(nominal)
    sp = np.ascontiguousarray(rig.sensor_params(nominal), dtype=float)
    ap = np.ascontiguousarray(rig.actuator_params(nominal), dtype=float)
    pp = np.ascontiguousarray(rig.plant_params(), dtype=float)
    stops = (float(rig.stops.z_min), float(rig.stops.z_max))
    ts = float(rig.sample_time)
    control_start = float(rig.control_start)
    rest = np.zeros(1)
    args = RigArgs(
        PlantArgs(sp, ap, pp, bool(rig.amplifier.sets_current), *stops),
        ts,
        control_start,
        sample_index(control_start, ts),
        integer("delay_samples", rig.delay_samples, minimum=0),
        rig.output_range,
        float(rig.sensor.noise_std),
        measure_many(sp, np.full(1, stops[0]), rest, rest, rest),
    )
    args.rest_reading.flags.writeable = False
    return args


class ScenarioArgs(NamedTuple):
    """What :func:`simulate` reads of a scenario for n runs on a rig, worked out once per
    scenario, rig and n (:func:`scenario_args`)."""

    #: Samples of each run.
    n_t: int
    #: Each run's position, m, and velocity, m/s, at t = 0, (n,).
    z0: np.ndarray
    v0: np.ndarray
    #: The noise-free reading the controllers start from, m, (1,) or (n,).
    y0: np.ndarray
    #: Each run's noise seed, (n,).
    seeds: np.ndarray


#: :func:`scenario_args` of the last scenarios simulated (:func:`_kept`).
_SCENARIOS: dict[tuple, tuple[tuple, ScenarioArgs]] = {}

#: How many (scenario, rig, n) triples :data:`_SCENARIOS` keeps.
_SCENARIOS_KEPT = 8


def scenario_args(scenario: Scenario, rig: RigArgs, n: int) -> ScenarioArgs:
    """:class:`ScenarioArgs` of ``n`` runs of ``scenario`` on the rig read as ``rig``, kept
    for the last :data:`_SCENARIOS_KEPT` triples (a scenario is frozen, its arrays
    read-only). The kept arrays go to the compiled loop and the controller's reset, which
    only read them.

    Raises
    ------
    MaglevError
        For a duration within the control start, a reference level or a start position
        outside the stops.
    """
    return _kept(_SCENARIOS, _SCENARIOS_KEPT, (scenario, rig), (n,),
                 lambda: _read_scenario(scenario, rig, n))


def _read_scenario(scenario: Scenario, rig: RigArgs, n: int) -> ScenarioArgs:
    """:func:`scenario_args`, worked out."""
    stops = (rig.plant.z_lo, rig.plant.z_hi)
    if scenario.duration <= rig.control_start:
        raise MaglevError(
            f"duration must exceed the rig's control start {rig.control_start:g} s; "
            f"got {scenario.duration:g} s"
        )
    _check_levels(scenario, stops)
    z_init, v_init = scenario.start_state(n, stops[0])
    if scenario.start_position is None:  # every run at rest on the support
        y_init = rig.rest_reading
    else:
        outside = (z_init < stops[0]) | (z_init > stops[1])
        if np.any(outside):
            raise MaglevError(
                f"start_position must lie within the stops [{stops[0]:g}, {stops[1]:g}] m; "
                f"got {z_init[outside][0]:g}"
            )
        # One reading per start position (a run alone: its own).
        starts, which = (z_init, [0]) if n == 1 else np.unique(z_init, return_inverse=True)
        rest = np.zeros(starts.size)
        y_init = measure_many(rig.plant.sp, starts, rest, rest, rest)[which]
    return ScenarioArgs(
        sample_index(scenario.duration, rig.ts) + 1, z_init, v_init, y_init, scenario.seeds(n)
    )


class StartArgs(NamedTuple):
    """What :func:`simulate` reads of a controller for the runs of a scenario on a rig,
    worked out once per controller and :class:`ScenarioArgs` (:func:`start_args`)."""

    #: :func:`compiled_loop` for the controller's kernel and the rig's force law.
    loop: Any
    #: The state columns of the controller's reference model.
    model: ModelSlots
    #: The runs' start, as the controller's reset would set it, (n, n_s): kept, so the
    #: loop gets a copy.
    states: np.ndarray


#: :func:`start_args` of the last runs simulated (:func:`_kept`).
_STARTS: dict[tuple, tuple[tuple, StartArgs]] = {}

#: How many (controller, scenario args) pairs :data:`_STARTS` keeps.
_STARTS_KEPT = 8


def start_args(controller: Any, rig: RigArgs, runs: ScenarioArgs) -> StartArgs:
    """:class:`StartArgs` of ``controller`` for ``runs`` (worked out on the rig read as
    ``rig``), kept for the last :data:`_STARTS_KEPT` pairs: a controller's parameters are
    fixed when it is built, and its start state depends on them and the start readings
    alone (:meth:`~maglevkit.control.base.Controller.fresh_state`; its current state is
    not read, and not changed)."""
    return _kept(_STARTS, _STARTS_KEPT, (controller, runs), (),
                 lambda: _read_start(controller, rig, runs))


def _read_start(controller: Any, rig: RigArgs, runs: ScenarioArgs) -> StartArgs:
    """:func:`start_args`, worked out."""
    slots = tuple(int(c) for c in controller.reference_slots)
    args = StartArgs(
        compiled_loop(type(controller).kernel, rig.plant.pp),
        ModelSlots(len(slots) == 2, *(slots or (0, 0))),
        controller.fresh_state(runs.z0.size, runs.y0),
    )
    args.states.flags.writeable = False
    return args


class Recording(NamedTuple):
    """What the loop keeps of the m runs of a chunk (filled in place): no full-resolution
    channel but ``z``; the metrics' sums and the outcomes' final window as it goes."""

    #: The position at every sample, m, (T, m): sample-major, the metrics' and the
    #: outcomes' input.
    z: np.ndarray
    #: The first C channels of :data:`CHANNELS` (as many as the saved ones need) at every
    #: ``every``-th sample, (C, m, T').
    kept: np.ndarray
    every: int
    #: The command u and the amplifier output q from sample ``tail_start`` on (the
    #: outcomes' final window), (2, T - tail_start, m).
    tail: np.ndarray
    tail_start: int
    #: The metrics' running sums (:func:`~maglevkit.sim.metrics.add_sample`) over the
    #: samples from ``first`` on, (3, m); their final part from ``final_from`` on.
    sums: np.ndarray
    first: int
    final_from: int


@njit(inline="always")
def _record(rec, k, j, saved, values):
    """Record run k's ``values`` (a tuple in :data:`CHANNELS` order) as its sample j: its
    position, its kept channels if j is their sample ``saved`` (-1 if it is not kept), its
    final window's u and q and its metrics' sums."""
    rec.z[j, k] = values[_Z]
    if saved >= 0:
        for c in range(rec.kept.shape[0]):
            rec.kept[c, k, saved] = values[c]
    if j >= rec.tail_start:
        rec.tail[_TAIL_U, j - rec.tail_start, k] = values[_U]
        rec.tail[_TAIL_Q, j - rec.tail_start, k] = values[_Q]
    if j >= rec.first:
        add_sample(rec.sums, k, values[_Z], values[_R], values[_I], j >= rec.final_from)


@njit(inline="always")
def _saved(rec, j):
    """Sample j's index among the kept samples, -1 if it is not kept."""
    return j // rec.every if j % rec.every == 0 else -1


@njit
def _hold(rec, held, k, j):
    """From sample j on, run k keeps the values it was recorded with last, ``held[:, k]``."""
    values = to_fixed_tuple(held[:, k].copy(), _N_CHANNELS)
    for jj in range(j, rec.z.shape[0]):
        _record(rec, k, jj, _saved(rec, jj), values)


@njit(inline="always")
def _finite_or(x, fallback):
    """``x`` if it is finite, else ``fallback``."""
    return x if np.isfinite(x) else fallback


def _loop(P, S, model, plant, clock, inputs, max_speed, max_current, rec, stop):
    """The time loop of the m runs of a chunk, all runs at each sample (steps 1-5 above).

    At each sample, a pass over the runs measures (for a batch read through a Hall sensor
    and a quantizing A/D, ``HALL_READINGS``: :func:`_hall_readings`), a second runs the
    controller (one run at a time: the controller's kernel updates its state row), a third
    actuates (for a batch, ``ACTUATIONS``: :func:`_actuations`), a fourth records what
    ``rec`` keeps; then :func:`~maglevkit.sim.stepper.advance_runs` integrates every run
    over the interval, runs innermost (vectorized). A run that stops is skipped by the
    controller's and the recording pass from then on (its lanes are still measured,
    actuated and integrated, and ignored); its remaining samples are recorded at once with
    its last values.

    It calls the controller's kernel ``u = control(p, s, y, r)`` by the global name
    ``control`` and integrates under the force law ``LAW``: :func:`compiled_loop` compiles
    one copy of this function for each kernel and law, with those globals as constants.

    Parameters
    ----------
    P : ndarray (1, n_p) or (m, n_p)
        Controller parameters, shared or per run.
    S : ndarray (m, n_s)
        Controller states after ``reset``; updated in place.
    model : ModelSlots
        The state columns of the controller's reference model, if any.
    plant : PlantArgs
        The rig's packed vectors, the amplifier's mode and the stops.
    clock : ClockArgs
        Sampling period, RK4 substeps, first controlled sample, samples of delay.
    inputs : InputArgs
        Reference, spike, force, added mass and noise per sample.
    max_speed, max_current : float
        Divergence bounds, m/s and A.
    rec : Recording
        Filled with the positions, the kept channels, the final window's u and q and the
        metrics' sums.
    stop : ndarray (m,) of int64
        Filled with the sample at which each run stopped integrating (T if it did not).
    """
    sp, ap, pp, current_mode, z_lo, z_hi = plant
    ts, substeps, k_start, delay = clock
    ref, spike, force, mass, noise, noise_std, z0, v0 = inputs
    m = S.shape[0]
    n_t = rec.z.shape[0]
    h = ts / substeps
    # The runs' state and held inputs, (m,) each (structure of arrays).
    z = z0.copy()
    v = v0.copy()
    i = np.zeros(m)
    u = np.zeros(m)
    q = np.zeros(m)
    dm = np.zeros(m)
    buf = np.zeros((delay + 1, m))  # the delay line: a slot of each run's commands per row
    held = np.zeros((len(CHANNELS), m))  # the values recorded last (0 before sample 0)
    alive = np.ones(m, dtype=np.bool_)
    stop[:] = n_t
    y = np.zeros(m)
    noise_j = np.empty(m)  # the runs' noise at the sample, V
    sensor = sp[SP.kind]
    adc_on = sp[SP.adc_on] != 0.0
    hall_adc = sensor == SENSOR_HALL and adc_on
    current_source = pp[PP.mode] == MODE_CURRENT  # derivs' coil law (a lag when tau > 0)
    shared_p = P.shape[0] == 1
    shared_r = ref.shape[0] == 1
    p0 = P[0]
    kept_at = 0
    for j in range(n_t):
        slot = j % (delay + 1)  # the command's slot in the delay line
        due = (j + 1) % (delay + 1)  # the slot of the command applied now
        for k in range(m):
            noise_j[k] = noise[k, j] * noise_std
        spike_j = spike[0, j]
        if hall_adc and m > 1:
            HALL_READINGS(sp, z, i, noise_j, u, spike_j, y)  # noqa: F821 (compiled_loop's)
        else:
            for k in range(m):
                y[k] = kind_measure(sensor, adc_on, sp, z[k], i[k], noise_j[k], u[k]) + spike_j
        # Steps 2 and 3: for a batch, a pass over the runs each (the actuator's vectorized);
        # a run alone has them at the head of the recording pass (one pass: 0.25 ms less
        # per 10 s run). Before the control start u = 0 A and the kernel is not called.
        if m > 1:
            if j >= k_start:
                for k in range(m):
                    if alive[k]:
                        p = p0 if shared_p else P[k]
                        u[k] = control(p, S[k], y[k], ref[0 if shared_r else k, j])  # noqa: F821
                    buf[slot, k] = u[k]
            ACTUATIONS(ap, buf[due], q)  # noqa: F821 (compiled_loop's)
        saved = kept_at // rec.every if j == kept_at else -1
        if j == kept_at:
            kept_at += rec.every
        for k in range(m):
            if not alive[k]:
                continue
            if m == 1:
                if j >= k_start:
                    u[k] = control(p0, S[k], y[k], ref[0, j])  # noqa: F821
                    buf[slot, k] = u[k]
                q[k] = actuate(ap, buf[due, k])
            if current_mode:
                i[k] = q[k]
            yk, uk, qk, ik = y[k], u[k], q[k], i[k]
            xm, vm = (S[k, model.x_m], S[k, model.v_m]) if model.present else (0.0, 0.0)
            values = (
                z[k],
                _finite_or(yk, held[_Y, k]),
                v[k],
                _finite_or(ik, held[_I, k]),
                _finite_or(uk, held[_U, k]),
                _finite_or(qk, held[_Q, k]),
                ref[0 if shared_r else k, j],
                _finite_or(xm, held[_XM, k]),
                _finite_or(vm, held[_VM, k]),
            )
            for c in range(_N_CHANNELS):
                held[c, k] = values[c]
            _record(rec, k, j, saved, values)
            if not (np.isfinite(yk) and np.isfinite(uk) and np.isfinite(qk) and np.isfinite(ik)):
                alive[k] = False
                stop[k] = j
                _hold(rec, held, k, j + 1)
                continue
            dm[k] = mass[0 if mass.shape[0] == 1 else k, j]
        if j == n_t - 1:
            break
        advance_runs(
            LAW, current_source, pp, z, v, i, q, force[0, j], dm, h, substeps, z_lo, z_hi  # noqa: F821
        )
        for k in range(m):
            if alive[k] and not (
                np.isfinite(z[k])
                and np.isfinite(v[k])
                and np.isfinite(i[k])
                and abs(v[k]) <= max_speed
                and abs(i[k]) <= max_current
            ):
                alive[k] = False
                stop[k] = j + 1
                _hold(rec, held, k, j + 1)


#: The loop compiled in this process for each controller kernel and force law
#: (:func:`compiled_loop`).
_LOOPS: dict[Any, Any] = {}

#: The batch's passes compiled in this process (:func:`_compiled_pass`).
_PASSES: dict[tuple, Any] = {}

#: The folders whose modules the compiled loop is made of (the controllers' kernels, the
#: plant's kernels, the integrator and this module).
_LOOP_SOURCES = ("control", "plant", "sim")


def _sources_stamp(files: list[Path]) -> str:
    """A digest of the modification times and sizes of ``files``."""
    stats = [(str(f), f.stat().st_mtime_ns, f.stat().st_size) for f in files]
    return hashlib.sha1(repr(stats).encode()).hexdigest()[:12]


def _hall_readings(sp, z, i, noise, u, spike, y):
    """Step 1 for the m runs of a batch read through a Hall sensor and a quantizing A/D
    (the paper's chain): each run's reading, m, into ``y`` (m,), from its ``z``, ``i``,
    last command ``u`` and ``noise`` V (m,), plus the shared ``spike``, m.

    The same arithmetic as :func:`~maglevkit.plant.kernels.measure`, with the sensor
    vector's entries taken into a tuple first: held in registers over the pass, which LLVM
    then vectorizes (it does not hoist loads from ``sp`` past the stores into ``y``, which
    might alias them). Compiled once, apart from the loop, for every kernel and law."""
    head = to_fixed_tuple(sp, _HALL_LENGTH)
    for k in range(z.size):
        y[k] = kind_measure(SENSOR_HALL, True, head, z[k], i[k], noise[k], u[k]) + spike


def _actuations(ap, u, q):
    """Step 3 for the m runs of a batch: each run's amplifier output for its command ``u``
    (m,) A, V or A into ``q`` (m,); :func:`~maglevkit.plant.kernels.actuate`'s arithmetic,
    with the actuator vector taken into a tuple first, so that LLVM vectorizes the pass (as
    :func:`_hall_readings`')."""
    head = to_fixed_tuple(ap, _ACTUATOR_LENGTH)
    for k in range(u.size):
        q[k] = actuate(head, u[k])


def _compiled_pass(fn: Any, stamp: str) -> Any:
    """A batch's pass ``fn`` (:func:`_hall_readings`, :func:`_actuations`) compiled and
    cached under the digest ``stamp`` of the modules it is made of (Numba's cache watches
    this module's file only)."""
    key = (fn.__name__, stamp)
    if key not in _PASSES:
        _PASSES[key] = _compiled_copy(fn, globals(), f"{fn.__name__}_{stamp}", cache=True)
    return _PASSES[key]


def _compiled_copy(fn: Any, scope: dict, name: str, cache: bool) -> Any:
    """``fn``'s code under the name ``name`` with the globals ``scope``, compiled
    (``nogil``, NumPy's error model) and, with ``cache``, kept in Numba's disk cache under
    that name."""
    copy = types.FunctionType(fn.__code__, scope, name)
    copy.__qualname__ = name
    copy.__doc__ = fn.__doc__
    return njit(nogil=True, error_model="numpy", cache=cache)(copy)


def compiled_loop(kernel: Any, pp: np.ndarray) -> Any:
    """:func:`_loop` compiled for one controller kernel and the force law of the plant
    vector ``pp``, cached on disk across processes.

    Numba does not cache a function that takes a function as an argument, so each kernel
    gets its own copy of :func:`_loop` that reads it as the global ``control``, and the
    law as the global ``LAW`` (a constant: only that law's equations are compiled, and the
    integrator's loop over runs vectorizes). The amplifier mode, the sensor kind and the
    A/D are read from the vectors: loop-invariant, LLVM moves their branches out of the
    loops over runs (both modes' integrators vectorize), so a copy for each bought no
    measurable speed and cost a compilation each (18 copies of the loop for a cold
    ``maglev reproduce``, 6 now). The copy is named after the kernel, the law and a digest
    of the files it is made of (the modules of :data:`_LOOP_SOURCES` and the kernel's
    own), so Numba's cache (beside this module, or in ``NUMBA_CACHE_DIR``) keeps one entry
    per kernel and law, and an edit of any of those files compiles the loop afresh. A
    kernel without a source file (typed at a prompt) gets a loop compiled in memory only.
    Only the combinations a process simulates are compiled.
    """
    law = int(pp[PP.law])
    key = (kernel, law)
    if key not in _LOOPS:
        py = kernel.py_func
        root = Path(__file__).resolve().parents[1]
        files = [f for folder in _LOOP_SOURCES for f in sorted((root / folder).glob("*.py"))]
        own = Path(py.__code__.co_filename)
        stamp = _sources_stamp([*files, own]) if own.is_file() else None
        name = re.sub(r"\W", "_", f"_loop_{py.__module__}_{py.__name__}_law{law}_{stamp}")
        passes = _sources_stamp(files)
        scope = {**globals(), "control": kernel, "LAW": law,
                 "HALL_READINGS": _compiled_pass(_hall_readings, passes),
                 "ACTUATIONS": _compiled_pass(_actuations, passes)}
        _LOOPS[key] = _compiled_copy(_loop, scope, name, cache=stamp is not None)
    return _LOOPS[key]


def sample_bytes(n_runs: int, n_samples: int) -> float:
    """The peak bytes :func:`simulate` allocates for ``n_runs`` runs of ``n_samples``."""
    return float(BYTES_PER_SAMPLE) * n_runs * n_samples


#: The longest noise stream or time grid of which :func:`_keeps_last` keeps the last one,
#: samples (1 MB).
_STREAM_KEPT = 2**17


def _keeps_last(make: Any) -> Any:
    """``make(n_t, arg)`` (an (n_t,) array), with its last result kept read-only when
    ``n_t`` is at most :data:`_STREAM_KEPT`: a run repeated with the same seed and length
    (a design loop, a benchmark) neither draws its noise nor builds its grid again. The
    engine only reads these arrays."""
    @functools.lru_cache(maxsize=1)
    def kept(n_t: int, arg: Any) -> np.ndarray:
        out = make(n_t, arg)
        out.flags.writeable = False
        return out

    @functools.wraps(make)
    def get(n_t: int, arg: Any) -> np.ndarray:
        return make(n_t, arg) if n_t > _STREAM_KEPT else kept(n_t, arg)

    return get


@_keeps_last
def _stream(n_t: int, seed: int) -> np.ndarray:
    """``default_rng(seed).standard_normal(n_t)``, (n_t,) (the draws cost 13 ns a sample)."""
    return np.random.default_rng(seed).standard_normal(n_t)


@_keeps_last
def _grid(n_t: int, ts: float) -> np.ndarray:
    """The sample times ``np.arange(n_t) * ts``, s, (n_t,) (13 us to build for 10 s); a
    trajectory gets a copy."""
    return np.arange(n_t) * ts


@functools.lru_cache(maxsize=8)
def _windows(n_t: int, ts: float, control_start: float) -> tuple[int, int, float]:
    """The metrics' window of runs of ``n_t`` samples of ``ts`` s controlled from
    ``control_start`` s on (:func:`~maglevkit.sim.metrics.metric_window`: first sample,
    samples of the final part, step), worked out once per grid (36 us)."""
    return metric_window(_grid(n_t, ts), control_start)


def _noise(seeds: np.ndarray, n_t: int, std: float) -> tuple[np.ndarray, float]:
    """The sensor noise of runs seeded ``seeds`` (m,): each run's stream of
    ``default_rng(seed).standard_normal(n_t)`` in a row of a read-only (m, n_t) array, and
    the factor, V, that scales it (``std``; zeros and 0 when ``std`` is not positive). The
    loop scales each draw as it reads it, so no scaled or sample-major copy is made."""
    m = seeds.size
    if std <= 0:
        draws, std = np.zeros((m, n_t)), 0.0  # pages of zeros, never written
    elif m == 1:  # a run alone: its stream (the kept one) as a row
        draws = _stream(n_t, int(seeds[0]))[None, :]
    else:
        draws = np.empty((m, n_t))
        for row, seed in zip(draws, seeds.tolist(), strict=True):
            np.random.default_rng(seed).standard_normal(out=row)
    draws.flags.writeable = False  # one array type for the loop, whichever the source
    return draws, std


def _joined(parts: list[np.ndarray]) -> np.ndarray:
    """The chunks' rows of one channel as one array (a single chunk is not copied)."""
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _batch_size(scenario: Scenario, params: np.ndarray) -> int:
    """The batch size n that the scenario's and the controller's (its ``params`` rows)
    sizes (1 or n) agree on."""
    sizes = (("scenario", scenario.batch_size), ("controller", params.shape[0]))
    n = max(sizes[0][1], sizes[1][1])
    for name, size in sizes:
        if size not in (1, n):
            raise MaglevError(f"the {name}'s batch size must be 1 or {n} to match; got {size} runs")
    return n


def _check_levels(scenario: Scenario, stops: tuple[float, float]) -> None:
    """Every reference level of the scenario must lie within the stops, m."""
    lo, hi = stops
    named = [("setpoint", np.asarray(scenario.setpoint))]
    named += [(f"steps[{k}]", np.array(v)) for k, (_, v) in enumerate(scenario.steps)]
    named += [(f"ramps[{k}]", np.array(v)) for k, (_, _, v) in enumerate(scenario.ramps)]
    for name, values in named:
        bad = values[(values < lo) | (values > hi)]
        if bad.size:
            raise MaglevError(
                f"{name} must be a position within the stops [{lo:g}, {hi:g}] m; "
                f"got {bad.flat[0]:g}"
            )


def _save_channels(save: Save | tuple | list | None, controller: Any) -> tuple[Save, tuple]:
    """The checked :class:`Save` and the channel names it keeps for this controller."""
    if not isinstance(save, Save):
        save = _SAVE if save is None else Save(channels=tuple(save))
    available = CHANNELS if len(controller.reference_slots) == 2 else _CHANNELS_NO_MODEL
    if save.channels is None:
        return save, available
    names = save.channels
    for name in names:
        if name not in available:
            raise MaglevError(
                f"save channel {name!r} needs a controller with a reference model; "
                f"{type(controller).__name__} has none"
            )
    return save, names


def simulate(
    rig: Any,
    controller: Any,
    scenario: Scenario,
    *,
    substeps: int = 4,
    save: Save | tuple | list | None = None,
    rules: OutcomeRules | None = None,
    nominal: Any = None,
    memory_budget: float = BUDGET_MB,
) -> Trajectory:
    """Run the sampled-data closed loop of ``controller`` on ``rig`` through ``scenario``.

    Parameters
    ----------
    rig : maglevkit.plant.Rig
        The plant, its instruments, the sampling time, the delay and the control start.
    controller : maglevkit.control.base.Controller
        Its parameters (1, n_p) or (n, n_p) fix or match the batch. It is not modified:
        the engine starts a copy afresh with :meth:`~Controller.reset`, first reading the
        noise-free measurement of the magnet resting on the support (or at the scenario's
        start position).
    scenario : Scenario
        The run or batch of runs; its batch size must be 1 or the batch size n.
    substeps : int
        RK4 steps per sample interval (>= 1); the step is ``Ts / substeps``.
    save : Save or sequence of str, optional
        Channels to keep and decimation; default: every channel, every sample.
    rules : OutcomeRules, optional
        Outcome thresholds; default :class:`OutcomeRules()`.
    nominal : maglevkit.plant.Rig, optional
        The rig the controller was designed and set up on, when ``rig`` is a different
        true plant (a model error): the controller's software reads the sensor through
        the nominal calibration and turns its current command into D/A volts with the
        nominal volts per ampere (:meth:`~maglevkit.plant.Rig.sensor_params`,
        :meth:`~maglevkit.plant.Rig.actuator_params`); everything physical is ``rig``'s.
        Its sampling period must be ``rig``'s. Default: ``rig`` itself.
    memory_budget : float
        The process's peak memory allowed, MB (:mod:`maglevkit.memory`); a batch whose
        samples (:func:`sample_bytes`) would exceed it is refused before it starts.

    Returns
    -------
    Trajectory
        n runs; ``time`` (T',), channels (n, T'), ``outcome`` (n,), ``metrics``.

    Raises
    ------
    MaglevError
        For a bad argument (the message names it). A failing run is an outcome, never an
        exception.
    """
    substeps = integer("substeps", substeps, minimum=1)
    rules = _RULES if rules is None else rules
    save, names = _save_channels(save, controller)
    plant_args = rig_args(rig, nominal)
    plant, ts, control_start, k_start, delay, q_limits, noise_std, _ = plant_args
    current_mode = plant.current_mode
    stops = (plant.z_lo, plant.z_hi)
    params = controller.params
    n = _batch_size(scenario, params)
    run_args = scenario_args(scenario, plant_args, n)
    n_t, z_init, v_init, _, seeds = run_args
    memory.require(
        f"a batch of {n} run(s) of {n_t:,} samples",
        sample_bytes(n, n_t),
        memory_budget,
        "shorten the duration, run fewer runs at once, or raise memory_budget",
    )
    t = _grid(n_t, ts)
    window_samples = max(1, int(round(rules.window / ts)))
    loop, model, start = start_args(controller, plant_args, run_args)
    clock = ClockArgs(ts, substeps, k_start, delay)
    states = start.copy()  # the loop updates the states in place

    chunk = max(1, min(CHUNK_BYTES // (len(CHANNELS) * 8 * n_t), -(-n // _WORKERS)))
    first, n_final, ts_grid = _windows(n_t, ts, control_start)
    tail_start = final_start(k_start, n_t, window_samples)
    # The loop keeps z at every sample, and the first channels up to the last one saved at
    # the saved samples (none when z at every sample is all that is saved).
    z_alone = save.every == 1 and tuple(names) == ("z",)
    n_channels = 0 if z_alone else 1 + max(map(CHANNELS.index, names))
    # With r and i kept at every sample, the metrics' sums are added up from them after the
    # loop (faster for a run alone), else in the loop as it goes: the same sums.
    sums_after = save.every == 1 and n_channels > max(_R, _I)
    n_kept = t[:: save.every].size

    def run_chunk(first_run: int) -> tuple:
        rows = slice(first_run, min(first_run + chunk, n))
        m = rows.stop - rows.start
        sig = scenario.signals(ts, control_start, rows)
        noise, scale = _noise(seeds[rows], n_t, noise_std)
        rec = Recording(
            np.empty((n_t, m)),
            np.empty((n_channels, m, n_kept)),
            save.every,
            np.empty((2, n_t - tail_start, m)),
            tail_start,
            new_sums(m),
            n_t if sums_after else first,
            n_t - n_final,
        )
        stop = np.empty(m, dtype=np.int64)
        p = params if params.shape[0] == 1 else params[rows]
        inputs = InputArgs(
            np.ascontiguousarray(sig.reference),
            sig.spike,
            sig.force,
            np.ascontiguousarray(sig.added_mass),
            noise,
            scale,
            z_init[rows],
            v_init[rows],
        )
        states_k = np.ascontiguousarray(states[rows])
        loop(p, states_k, model, plant, clock, inputs, rules.max_speed, rules.max_current,
             rec, stop)
        del sig, noise, inputs  # free the inputs before the metrics' temporaries (memory budget)
        code = classify(rec.z, rec.tail[_TAIL_U], rec.tail[_TAIL_Q], stop, k_start, *stops,
                        *q_limits, p[:, list(controller.limit_columns)],
                        rules.saturation_fraction)
        sums = rec.sums
        if sums_after:
            zw, rw, iw = (rec.kept[c, :, first:] for c in (_Z, _R, _I))
            sums = window_sums(zw, rw, iw, n_t - first - n_final)
        metrics = window_metrics(t[first:], rec.z[first:], sums, n_final, ts_grid)
        kept = {name: rec.kept[CHANNELS.index(name)] for name in names if n_channels}
        if n_channels == 0:
            kept["z"] = np.ascontiguousarray(rec.z.T)  # run-major; a run alone: a view
        return code, t[np.minimum(stop, n_t - 1)], metrics, kept

    firsts = range(0, n, chunk)
    if len(firsts) == 1:
        parts = [run_chunk(0)]
    else:
        with ThreadPoolExecutor(max_workers=_WORKERS) as pool:
            parts = list(pool.map(run_chunk, firsts))
    codes, ends, metrics, kept = zip(*parts, strict=True)
    channels = kept[0] if len(kept) == 1 else {
        name: np.concatenate([part[name] for part in kept]) for name in names
    }

    return Trajectory(
        t[:: save.every].copy(),  # the grid is kept (_grid): the trajectory's own copy
        channels,
        _OUTCOME_NAMES[_joined(codes)],
        _joined(ends),
        metrics[0] if len(metrics) == 1 else Metrics.concatenate(list(metrics)),
        ts,
        control_start,
        "A" if current_mode else "V",
    )
