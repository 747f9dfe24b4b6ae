"""What a design must meet: the stated specifications (:class:`Specs`) and the margins a
robust loop keeps (:class:`Margins`, :class:`MarginFloor`).

Plain data, without python-control: the commands read and check ``--spec`` and print
margins without loading it. :mod:`maglevkit.control.design` computes the gains from these.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from typing import Any

from maglevkit.control.reference import PAPER_OMEGA_N, PAPER_ZETA
from maglevkit.errors import MaglevError
from maglevkit.plant.rigmap import RigMap
from maglevkit.validate import finite, in_range, integer, non_negative, parse_number, positive


def _spec(default: Any, unit: str) -> Any:
    """A field of :class:`Specs` with its unit (for a controller file's comments)."""
    return dataclasses.field(default=default, metadata={"unit": unit})


@dataclasses.dataclass(frozen=True)
class Specs:
    """The stated design specifications; every default gain follows from these.

    Attributes
    ----------
    pd_settling_time : float
        PD step settling time, s, 2 % band (section 4: 0.16 s).
    pd_damping : float
        Damping ratio of the PD's continuous design pole pair (1: critically damped, the
        fastest pair without overshoot).
    derivative_bandwidth : float
        Bandwidth of the PD's derivative filter, rad/s.
    omega_n, zeta : float
        The reference model, rad/s and 1 (section 4: 4.5, 0.89).
    tdc_error_poles : tuple of float
        Two error poles of TDC with the paper's observer, rad/s. With its model-based
        acceleration estimate, the time-delay estimate turns ``k1 e + k2 e'`` into an
        integral action of gain 1/L, and the error obeys (ideal velocity, L = Ts)
        ``e''' + a_m2 e'' + (a_m1 - k2/L) e' - (k1/L) e = 0``: the pole sum is fixed at
        ``-a_m2`` and the third pole lands at ``-(a_m2 + p1 + p2)``. The default puts all
        three at ``-a_m2/3``.
    tdc_fd_error_poles : tuple of float
        The error poles of TDC with the finite-difference estimate, rad/s: a true
        acceleration estimate, so ``paper/NOTES.md`` item 6 applies,
        ``e'' + (a_m2 - k2) e' + (a_m1 - k1) e = 0``.
    tdc_rate_error_poles : tuple of float
        The same for TDC with the observer's velocity rate, rad/s.
    observer_pole : float
        The reduced-order observer's error pole ``-(a_m2 + K)``, rad/s, of the paper's TDC.
    tdc_rate_observer_pole : float
        The observer's error pole of TDC with the observer's velocity rate, rad/s. Its
        velocity estimate lags the true one at this pole inside the error loop: -300 rad/s
        (15 x the error poles, above the estimation pole) is the slowest round value that
        gives a phase margin of at least 40 deg on the paper rig's linearization (-100
        gives 17 deg, -200 gives 34 deg); faster poles pass more sensor noise.
    tde_pole : float
        The time-delay-estimation pole, rad/s, of the variants with a true acceleration
        estimate. With a delayed acceleration that responds to ``u``, the estimation error
        of ``h + d`` shrinks by ``1 - b/B_bar`` per sample, so ``B_bar = b / (1 - exp(p Ts))``
        puts it at ``p``. The default -200 rad/s (``B_bar = 5.5 b``) sits a factor 10 above
        the error poles, below the Hall sensor's coil feedthrough (on the paper rig the
        reading's response to current outweighs the magnet's above about 600 rad/s), and
        a factor 6 below the coil's corner ``R/L`` = 1285 rad/s. ``B_bar = b`` (a deadbeat
        estimate, ``p = -inf``) drives the paper rig into the solenoid.
    difference_bandwidth : float
        Bandwidth of TDC's finite-difference filters, rad/s: 5 x ``|tde_pole|``, so each
        filter adds 11 deg of lag at the estimation loop's bandwidth while it still cuts the
        double-differenced sensor noise (at 3000 rad/s the filter hardly filters at 1 kHz).
    pid_integral_pole : float
        The PID's integral pole, rad/s, beside the PD's pole pair (:mod:`~maglevkit.control
        .pid`): a quarter of the pair's 38 rad/s on the paper rig, so the integrator, which
        only makes up the force law's error, hardly changes the step response.
    gs_nodes : float
        Operating points in the gain schedule's table (an integer, 2 to 16).
    gs_z_lo, gs_z_hi : float
        The table's span, m: 0.5 to 2.5 mm covers the paper's 0.6-2.6 mm sweep but its ends.
        On another rig a default end is mapped to the rig's design point and stops
        (:meth:`gs_span`); a value given (``--spec``) is used as it is.
    smc_surface_pole : float
        The sliding surface's pole ``-lam``, rad/s: near the PD pair's 38 rad/s.
    smc_reaching_gain : float
        The reaching gain ``eta``, m/s^2: the matched error the switching term overcomes
        (a 30 % mass error is 3 m/s^2 of weight per unit mass).
    smc_boundary_layer : float
        The boundary layer's half-width ``phi``, m/s; inside it the switching gain
        ``eta / phi`` puts a pole at -100 rad/s with the defaults.
    lqg_position, lqg_velocity, lqg_integral, lqg_current : float
        Bryson's weights of the LQR (m, m/s, m s, A): the largest position error, velocity,
        integrated error and current deviation wanted.
    lqg_accel_noise : float
        The Kalman filter's acceleration disturbance, m/s^2 (standard deviation per sample).
    lqg_position_noise : float
        The Kalman filter's measurement noise, m (standard deviation): about the paper
        rig's sensor noise plus half an A/D step seen through the calibration.
    """

    pd_settling_time: float = _spec(0.16, "s")
    pd_damping: float = _spec(1.0, "")
    derivative_bandwidth: float = _spec(500.0, "rad/s")
    omega_n: float = _spec(PAPER_OMEGA_N, "rad/s")
    zeta: float = _spec(PAPER_ZETA, "")
    tdc_error_poles: tuple[float, float] = _spec((-2.67, -2.67), "rad/s")
    tdc_fd_error_poles: tuple[float, float] = _spec((-20.0, -20.0), "rad/s")
    tdc_rate_error_poles: tuple[float, float] = _spec((-20.0, -20.0), "rad/s")
    observer_pole: float = _spec(-100.0, "rad/s")
    tdc_rate_observer_pole: float = _spec(-300.0, "rad/s")
    tde_pole: float = _spec(-200.0, "rad/s")
    difference_bandwidth: float = _spec(1000.0, "rad/s")
    pid_integral_pole: float = _spec(-10.0, "rad/s")
    gs_nodes: float = _spec(5.0, "")
    gs_z_lo: float = _spec(0.5e-3, "m")
    gs_z_hi: float = _spec(2.5e-3, "m")
    smc_surface_pole: float = _spec(-30.0, "rad/s")
    smc_reaching_gain: float = _spec(5.0, "m/s^2")
    smc_boundary_layer: float = _spec(0.05, "m/s")
    lqg_position: float = _spec(0.1e-3, "m")
    lqg_velocity: float = _spec(0.02, "m/s")
    lqg_integral: float = _spec(0.1e-3, "m s")
    lqg_current: float = _spec(0.02, "A")
    lqg_accel_noise: float = _spec(2.0, "m/s^2")
    lqg_position_noise: float = _spec(10e-6, "m")

    def __post_init__(self) -> None:
        positive("pd_settling_time", self.pd_settling_time)
        in_range("pd_damping", self.pd_damping, 0.3, 2.0)
        positive("derivative_bandwidth", self.derivative_bandwidth)
        positive("omega_n", self.omega_n)
        positive("zeta", self.zeta)
        for name in ("tdc_error_poles", "tdc_fd_error_poles", "tdc_rate_error_poles"):
            poles = getattr(self, name)
            if len(poles) != 2:
                raise MaglevError(f"{name} must be two poles in rad/s; got {poles!r}")
            for k, p in enumerate(poles):
                if not finite(f"{name}[{k}]", p) < 0:
                    raise MaglevError(f"{name}[{k}] must be a stable pole < 0 rad/s; got {p!r}")
        for name in ("observer_pole", "tdc_rate_observer_pole", "tde_pole"):
            if not finite(name, getattr(self, name)) < 0:
                raise MaglevError(f"{name} must be < 0 rad/s; got {getattr(self, name)!r}")
        positive("difference_bandwidth", self.difference_bandwidth)
        for name in ("pid_integral_pole", "smc_surface_pole"):
            if not finite(name, getattr(self, name)) < 0:
                raise MaglevError(f"{name} must be < 0 rad/s; got {getattr(self, name)!r}")
        integer("gs_nodes", self.gs_nodes, 2, 16)
        positive("gs_z_hi", self.gs_z_hi)  # > gs_z_lo on the rig: gs_span
        non_negative("gs_z_lo", self.gs_z_lo)
        for name in ("smc_reaching_gain", "smc_boundary_layer", "lqg_position", "lqg_velocity",
                     "lqg_integral", "lqg_current", "lqg_accel_noise", "lqg_position_noise"):
            positive(name, getattr(self, name))

    @classmethod
    def unit(cls, name: str) -> str:
        """The unit of field ``name`` (``""`` for a pure number)."""
        return next(f.metadata["unit"] for f in dataclasses.fields(cls) if f.name == name)

    @classmethod
    def from_dict(cls, data: Any, prefix: str = "") -> Specs:
        """Checked specifications from a table of every field (a controller file's).

        Raises
        ------
        MaglevError
            For a table that is not one, an unknown or missing field, or a bad value; the
            message names it (after ``prefix``).
        """
        if not isinstance(data, dict):
            raise MaglevError(f"{prefix.rstrip('.')} must be a table of specifications")
        for key in data:
            if key not in cls.names():
                raise MaglevError(
                    f"{prefix}{key} is not a specification; allowed: {', '.join(cls.names())}"
                )
        values: dict[str, Any] = {}
        for f in dataclasses.fields(cls):
            if f.name not in data:
                raise MaglevError(f"{prefix}{f.name} is missing")
            value = data[f.name]
            pair = isinstance(f.default, tuple)
            ok = (
                isinstance(value, list) and all(_is_number(v) for v in value)
                if pair else _is_number(value)
            )
            if not ok:
                want = "two numbers [p1, p2]" if pair else "a number"
                raise MaglevError(f"{prefix}{f.name} must be {want}; got {value!r}")
            values[f.name] = tuple(float(v) for v in value) if pair else float(value)
        try:
            return cls(**values)
        except MaglevError as exc:
            raise MaglevError(f"{prefix}{exc}") from None

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The field names, in declaration order: what a user may set."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_pairs(cls, pairs: Iterable[tuple[str, str]]) -> Specs:
        """The defaults with some fields set from text, e.g. ``("omega_n", "6")``.

        Parameters
        ----------
        pairs : iterable of (str, str)
            ``(name, value)``: ``name`` a field of :class:`Specs`; ``value`` a number in the
            field's unit (s, rad/s or 1), or for a pair of poles two numbers in rad/s
            separated by a comma (``"-30,-30"``). A later pair overrides an earlier one.

        Returns
        -------
        Specs
            Checked by :meth:`__post_init__`.

        Raises
        ------
        MaglevError
            For an unknown name (the message lists the allowed ones), or a value that is
            not a number, or one that the field does not allow (the message names it).
        """
        defaults = cls()
        changes: dict[str, Any] = {}
        for name, text in pairs:
            if name not in cls.names():
                raise MaglevError(
                    f"specification name must be one of {', '.join(cls.names())}; got {name!r}"
                )
            if isinstance(getattr(defaults, name), tuple):
                changes[name] = tuple(parse_number(name, t) for t in text.split(","))
            else:
                changes[name] = parse_number(name, text)
        return dataclasses.replace(defaults, **changes)

    def gs_span(self, rig: Any, z0: float) -> tuple[float, float]:
        """The gain schedule's span on ``rig`` designed at ``z0`` m, (low, high) m: each end
        at its default mapped from the paper's rig by :class:`~maglevkit.plant.rigmap
        .RigMap` (``z0 + s (z - 1 mm)``, s the rig's scale), an end set explicitly as it is;
        the paper's rig keeps 0.5-2.5 mm.

        Raises
        ------
        MaglevError
            When the ends cross (one set, the other mapped).
        """
        m = RigMap.to(rig, z0=z0)
        defaults = Specs()
        lo, hi = (
            value if m.identity or value != getattr(defaults, name) else m.position(value)
            for name, value in (("gs_z_lo", self.gs_z_lo), ("gs_z_hi", self.gs_z_hi))
        )
        if not hi > lo:
            raise MaglevError(f"gs_z_hi must be > gs_z_lo = {lo:g} m on this rig; got {hi:g} m")
        return lo, hi

    def changed(self) -> dict[str, Any]:
        """The fields that differ from the defaults, by name, in declaration order."""
        defaults = Specs()
        values = {n: getattr(self, n) for n in self.names()}
        return {n: v for n, v in values.items() if v != getattr(defaults, n)}


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@dataclasses.dataclass(frozen=True)
class Margins:
    """Stability margins of a loop broken at the plant input.

    Attributes
    ----------
    gain_upper : float
        Factor by which the loop gain may rise before instability (``inf`` if none).
    gain_lower : float
        Factor (< 1) to which it may fall before instability (0 if none): the unstable
        plant needs a minimum gain.
    phase : float
        Phase margin, degrees (``inf`` without a gain crossover).
    crossover : float
        Gain-crossover frequency, rad/s (``nan`` without one).
    """

    gain_upper: float
    gain_lower: float
    phase: float
    crossover: float



@dataclasses.dataclass(frozen=True)
class MarginFloor:
    """The least stability margins a loop should have before it is called robust.

    Attributes
    ----------
    gain_db : float
        Gain margin, dB, each way: the loop gain may rise by this much, and (the plant is
        unstable, so the loop needs a least gain) fall by this much, before instability.
        6 dB (a factor 2) is the textbook floor.
    phase_deg : float
        Phase margin, degrees; 30 deg is the textbook floor (at 30 deg the closed loop
        peaks at about 2 in sensitivity).
    """

    gain_db: float = 6.0
    phase_deg: float = 30.0

    def shortfalls(self, m: Margins) -> list[str]:
        """What in ``m`` is below this floor, in words; empty when nothing is."""
        out = []
        up = _db(m.gain_upper)
        down = -_db(m.gain_lower) if m.gain_lower > 0 else math.inf
        if up < self.gain_db:
            out.append(f"gain margin up {up:.2f} dB < {self.gain_db:g} dB")
        if down < self.gain_db:
            out.append(
                f"gain margin down {down:.2f} dB < {self.gain_db:g} dB "
                f"(at x{m.gain_lower:.3g} of its gain the loop is unstable)"
            )
        if abs(m.phase) < self.phase_deg:
            out.append(f"phase margin {m.phase:.3g} deg < {self.phase_deg:g} deg")
        return out


def _db(factor: float) -> float:
    """A gain factor in dB (``inf`` for an infinite factor)."""
    return math.inf if not math.isfinite(factor) else 20.0 * math.log10(factor)


#: The margins below which ``maglev design`` and the report warn about a loop.
MARGIN_FLOOR = MarginFloor()


