"""What happens during a run: the reference profile, the disturbances, the load and the seeds.

A :class:`Scenario` is a frozen, validated description in SI units. Its set-point, added
mass and seed may be arrays of shape (n,), which makes it a batch of n runs; every other
field is shared by the runs. :meth:`Scenario.signals` turns it into per-sample arrays on
the engine's time grid.

Timing convention: an event at time ``t`` acts from the first sample ``t_j = j Ts >= t``
(times within ``1e-9 Ts`` of a sample count as that sample).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from maglevkit.errors import MaglevError
from maglevkit.validate import finite, integer, non_negative, positive

#: Tolerance, in samples, for an event time to count as falling on a sample.
_TIME_TOL = 1e-9

#: The largest signals :meth:`Scenario.signals` keeps for a repeated call, bytes (all four
#: arrays; 10 s at 1 kHz of a run alone is 320 kB).
SIGNALS_KEPT_BYTES = 2**22


class Signals(NamedTuple):
    """Per-sample inputs of a run, each of shape (1, T) when shared or (n, T) per run.

    Attributes
    ----------
    reference : ndarray
        The command r_j the controller receives at sample j, m.
    spike : ndarray
        Added to the measured position at sample j, m.
    force : ndarray
        External force on the magnet held over the interval [t_j, t_j+1), N.
    added_mass : ndarray
        Load mass added to the magnet over [t_j, t_j+1), kg.
    """

    reference: np.ndarray
    spike: np.ndarray
    force: np.ndarray
    added_mass: np.ndarray


def _batch_field(name: str, value: Any, check) -> np.ndarray:
    """A scalar or 1-D field as a read-only float array of shape (1,) or (n,)."""
    arr = np.atleast_1d(np.asarray(value, dtype=object))
    if arr.ndim != 1 or arr.size == 0:
        raise MaglevError(f"{name} must be a number or a non-empty 1-D array; got {value!r}")
    out = np.array([check(f"{name}[{k}]" if arr.size > 1 else name, x) for k, x in enumerate(arr)])
    out.setflags(write=False)
    return out


def _events(name: str, value: Any, width: int, checks) -> tuple[tuple[float, ...], ...]:
    """A sequence of fixed-width tuples of numbers, each checked by ``checks``."""
    try:
        rows = [tuple(row) for row in value]
    except TypeError:
        raise MaglevError(f"{name} must be a sequence of {width}-tuples; got {value!r}") from None
    out = []
    for k, row in enumerate(rows):
        if len(row) != width:
            raise MaglevError(f"{name}[{k}] must be a {width}-tuple; got {row!r}")
        out.append(tuple(check(f"{name}[{k}]", x) for check, x in zip(checks, row, strict=True)))
    return tuple(out)


def _seed(name: str, value: Any) -> int:
    seed = integer(name, value, minimum=0)
    if seed >= 2**63:
        raise MaglevError(f"{name} must be a whole number < 2**63; got {seed}")
    return seed


def sample_index(time: float, sample_time: float) -> int:
    """The first sample index j with ``j * sample_time >= time`` (within 1e-9 of a sample).

    Parameters
    ----------
    time : float
        Event time, s.
    sample_time : float
        Sampling period Ts, s.

    Returns
    -------
    int
    """
    return int(np.ceil(time / sample_time - _TIME_TOL))


@dataclass(frozen=True, eq=False)
class Scenario:
    """One run, or a batch of runs, as events in time.

    Parameters
    ----------
    duration : float
        Length of the run, s (> 0). The time grid is ``0, Ts, ..., duration``.
    setpoint : float or array_like (n,)
        Height of the first reference step, m. The reference is 0 before it.
    setpoint_time : float or None
        When the first step happens, s. ``None`` (default) means the rig's control start.
    steps : sequence of (time s, value m)
        Later set-point changes: from ``time`` on the reference is ``value``.
    ramps : sequence of (start s, end s, value m)
        Linear moves: the reference goes linearly from its value at ``start`` to ``value``
        at ``end`` (> start), then stays there. A ramp's interval may not contain any
        other reference event.
    spikes : sequence of (time s, amplitude m)
        A one-sample spike added to the measured position (the paper's Fig. 12 reading).
    force_impulses : sequence of (time s, impulse N·s)
        A force pulse of ``impulse / Ts`` N held over one sample interval.
    force_steps : sequence of (time s, force N)
        A constant external force (upward positive) from ``time`` on.
    added_mass : float or array_like (n,)
        Load mass carried from the start, kg (>= 0).
    mass_steps : sequence of (time s, mass kg)
        Load mass added (or, if negative, removed) from ``time`` on. The total added mass
        may never be negative.
    seed : int or array_like (n,)
        Seed of each run's noise generator, ``numpy.random.default_rng(seed)``. A scalar
        seed gives every run of a batch the same noise.
    start_position : float or array_like (n,), optional
        The magnet's position at t = 0, m (within the stops); default: at rest on the
        support (``z_min``). With a rig whose control starts at 0 s, the region of
        attraction's initial states.
    start_velocity : float or array_like (n,)
        The magnet's velocity at t = 0, m/s (default 0).

    Raises
    ------
    MaglevError
        Naming the offending field.
    """

    duration: float = 10.0
    setpoint: Any = 1e-3
    setpoint_time: float | None = None
    steps: Any = ()
    ramps: Any = ()
    spikes: Any = ()
    force_impulses: Any = ()
    force_steps: Any = ()
    added_mass: Any = 0.0
    mass_steps: Any = ()
    seed: Any = 0
    start_position: Any = None
    start_velocity: Any = 0.0
    _n: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        duration = positive("duration", self.duration)
        put("duration", duration)

        def time(name: str, value: Any) -> float:
            t = non_negative(name, value)
            if t > duration:
                raise MaglevError(f"{name} must be a time in [0, {duration:g}] s; got {value!r}")
            return t

        put("setpoint", _batch_field("setpoint", self.setpoint, finite))
        put("added_mass", _batch_field("added_mass", self.added_mass, non_negative))
        put("seed", _batch_field("seed", self.seed, _seed).astype(np.int64))
        if self.start_position is not None:
            put("start_position", _batch_field("start_position", self.start_position, finite))
        put("start_velocity", _batch_field("start_velocity", self.start_velocity, finite))
        if self.setpoint_time is not None:
            put("setpoint_time", time("setpoint_time", self.setpoint_time))
        put("steps", _events("steps", self.steps, 2, (time, finite)))
        put("ramps", _events("ramps", self.ramps, 3, (time, time, finite)))
        put("spikes", _events("spikes", self.spikes, 2, (time, finite)))
        put("force_impulses", _events("force_impulses", self.force_impulses, 2, (time, finite)))
        put("force_steps", _events("force_steps", self.force_steps, 2, (time, finite)))
        put("mass_steps", _events("mass_steps", self.mass_steps, 2, (time, finite)))

        for k, (t0, t1, _) in enumerate(self.ramps):
            if t1 <= t0:
                raise MaglevError(f"ramps[{k}] must end after it starts; got {t0:g} s to {t1:g} s")
        if self.setpoint_time is not None:
            starts = [("setpoint_time", self.setpoint_time)]
        else:
            starts = []
        starts += [(f"steps[{k}]", t) for k, (t, _) in enumerate(self.steps)]
        starts += [(f"ramps[{k}]", t0) for k, (t0, _, _) in enumerate(self.ramps)]
        for k, (t0, t1, _) in enumerate(self.ramps):
            for other, t in starts:
                if other != f"ramps[{k}]" and t0 < t < t1:
                    raise MaglevError(
                        f"ramps[{k}] ({t0:g} s to {t1:g} s) overlaps {other} at {t:g} s"
                    )

        masses = sorted(self.mass_steps)
        total = float(np.min(self.added_mass)) + np.cumsum([dm for _, dm in masses])
        if total.size and total.min() < 0:
            raise MaglevError(
                f"mass_steps must never make the added mass negative; it reaches {total.min():g} kg"
            )

        batched = ("setpoint", "added_mass", "seed", "start_velocity") + (
            ("start_position",) if self.start_position is not None else ()
        )
        sizes = {name: getattr(self, name).size for name in batched}
        n = max(sizes.values())
        for name, size in sizes.items():
            if size not in (1, n):
                raise MaglevError(
                    f"{name} must have 1 or {n} values to match the batch; got {size}"
                )
        put("_n", n)

    @property
    def batch_size(self) -> int:
        """The number of runs n (1 unless a batch field is an array of n values)."""
        return self._n

    def start_state(self, n: int, z_rest: float) -> tuple[np.ndarray, np.ndarray]:
        """Each of ``n`` runs' position (m; ``z_rest`` without a start position) and velocity
        (m/s) at t = 0, two (n,) float arrays."""
        z = np.full(n, z_rest) if self.start_position is None else self.start_position
        return (np.array(np.broadcast_to(z, (n,)), dtype=float),  # writable copies: one
                np.array(np.broadcast_to(self.start_velocity, (n,)), dtype=float))  # type

    def seeds(self, n: int) -> np.ndarray:
        """The seed of each of ``n`` runs, (n,) int64."""
        return np.broadcast_to(self.seed, (n,))

    def reference_events(self, control_start: float) -> list[tuple[float, float, np.ndarray]]:
        """The reference profile as time-ordered ``(start s, end s, value m)`` events.

        A step has ``end == start``. Values are (1,) or (n,) arrays.
        """
        t_first = control_start if self.setpoint_time is None else self.setpoint_time
        events = [(t_first, t_first, self.setpoint)]
        events += [(t, t, np.array([v])) for t, v in self.steps]
        events += [(t0, t1, np.array([v])) for t0, t1, v in self.ramps]
        return sorted(events, key=lambda e: e[0])

    def signals(self, sample_time: float, control_start: float, rows: slice) -> Signals:
        """The per-sample inputs on the grid ``j * sample_time``, j = 0..T-1.

        The arrays are read-only: the last signals built (up to
        :data:`SIGNALS_KEPT_BYTES`) are kept and returned again when this scenario is asked
        for the same grid and rows (a run repeated in a design loop or a benchmark; they
        cost 45 us to build for a 10 s run).

        Parameters
        ----------
        sample_time : float
            Ts, s.
        control_start : float
            Time of the first set-point step when ``setpoint_time`` is None, s.
        rows : slice
            Which runs of the batch to build (a per-run signal is cut to these rows).

        Returns
        -------
        Signals
            Arrays of shape (1, T) or (len(rows), T).
        """
        key = (self, float(sample_time), float(control_start), rows.start, rows.stop, rows.step)
        kept = _KEPT_SIGNALS[0]
        if kept is not None and kept[0] == key:
            return kept[1]
        signals = self._signals(*key[1:3], rows)
        for values in signals:
            values.flags.writeable = False
        if sum(values.nbytes for values in signals) <= SIGNALS_KEPT_BYTES:
            _KEPT_SIGNALS[0] = (key, signals)
        return signals

    def _signals(self, sample_time: float, control_start: float, rows: slice) -> Signals:
        """:meth:`signals`, built."""
        n_samples = sample_index(self.duration, sample_time) + 1
        t = np.arange(n_samples) * sample_time
        tol = _TIME_TOL * sample_time

        def cut(values: np.ndarray) -> np.ndarray:
            return values[rows, None] if values.size > 1 else values[:, None]

        reference = np.zeros((1, n_samples))
        for t0, t1, value in self.reference_events(control_start):
            j0 = sample_index(t0, sample_time)
            level = reference[:, j0 - 1 : j0] if j0 > 0 else np.zeros((1, 1))
            after = int(np.searchsorted(t, t0 - tol))  # t >= t0 - tol from here on
            share = np.clip((t[after:] - t0) / (t1 - t0), 0.0, 1.0) if t1 > t0 else 1.0
            new = level + (cut(value) - level) * share
            if new.shape[0] > reference.shape[0]:  # a per-run level: one row per run
                reference = np.repeat(reference, new.shape[0], axis=0)
            reference[:, after:] = new

        spike = np.zeros((1, n_samples))
        for when, amplitude in self.spikes:
            spike[0, sample_index(when, sample_time)] += amplitude

        force = np.zeros((1, n_samples))
        for when, impulse in self.force_impulses:
            force[0, sample_index(when, sample_time)] += impulse / sample_time
        for when, level in self.force_steps:
            force[0, sample_index(when, sample_time) :] += level

        mass = np.zeros((1, n_samples)) + cut(self.added_mass)
        for when, dm in self.mass_steps:
            mass[:, sample_index(when, sample_time) :] += dm

        return Signals(reference, spike, force, mass)


#: The last signals built and their key, (scenario, Ts, control start, rows' start, stop,
#: step) (:meth:`Scenario.signals`); one slot, so it holds one scenario alive at most.
_KEPT_SIGNALS: list[tuple[tuple, Signals] | None] = [None]
