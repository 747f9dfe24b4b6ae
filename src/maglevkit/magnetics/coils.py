"""The square air-core solenoid of section 2 as a set of straight filaments.

Winding model
-------------
The winding fills the box between a square core of half-width ``core_half_width`` and a
square outside of half-width ``outer_half_width``, over ``height``, centred on the
origin with its axis along z. It has ``layers`` layers of ``turns_per_layer`` turns. Each
turn is one closed square filament through the centre of its wire: layer ``k``
(0 innermost) has half-width ``core + (k + 1/2) p_r`` with the radial pitch
``p_r = (outer - core) / layers``; turn ``j`` (0 lowest) sits at
``z = -height/2 + (j + 1/2) p_z`` with ``p_z = height / turns_per_layer``. The defaults
(the paper's "compactly wound" coil) fill the window exactly: ``p_r = p_z`` = the wire
diameter. The helical pitch of real turns and the layer-to-layer crossings are ignored;
each turn is a plane square with sharp corners.

Inductance
----------
The self-inductance is the double sum of Neumann's formula over all pairs of the
coil's straight filaments, ``L = sum_pq M_pq``. Perpendicular filaments have
``M_pq = 0``. For parallel filaments with axial spans ``[a1, a2]``, ``[b1, b2]`` at
perpendicular distance ``d`` (Grover, *Inductance Calculations*, ch. 7):

``M = (mu0 / 4 pi) s [F(a2 - b1) - F(a1 - b1) - F(a2 - b2) + F(a1 - b2)]``,
``F(u) = u asinh(u / d) - sqrt(u^2 + d^2)``,

with ``s = +1`` for equal and ``-1`` for opposite current directions. A filament's
pairing with itself uses ``d`` = the geometric mean radius of a round wire,
``GMR = exp(-1/4) d_wire / 2`` (uniform current, low frequency); this includes the
wire's internal inductance. Between two different turns the centre distance is exact
as well, since the geometric mean distance of two round wires is the distance of their
centres. For a single square loop this reproduces Grover's
``L = (2 mu0 a / pi)(ln(a / r) - 0.524)`` (side ``a``, wire radius ``r``). What the method
leaves out is the geometry: the corners (exact only for filaments), the helical pitch,
the crossings, and the packing of real wire. For a compactly wound coil these make a
difference of the order of 1–3 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from maglevkit import validate
from maglevkit.errors import MaglevError
from maglevkit.magnetics.segments import MU0_OVER_4PI, field_and_gradient

#: Resistivity temperature coefficient of annealed copper at 20 degC, 1/K.
COPPER_ALPHA_20C = 3.93e-3

#: Resistance of AWG 24 copper wire at 20 degC, ohm/m (paper/NOTES.md).
AWG24_OHM_PER_M = 84.2e-3


def _fits(name: str, count: int, pitch_total: float, wire: float, what: str) -> None:
    """Raise unless ``count`` wires of diameter ``wire`` fit in ``pitch_total``."""
    if count * wire > pitch_total * (1 + 1e-9):
        allowed = math.floor(pitch_total / wire * (1 + 1e-9))
        raise MaglevError(
            f"{name} must be a whole number from 1 to {allowed} ({what} "
            f"{pitch_total:g} m / wire_diameter {wire:g} m); got {count}"
        )


def _axis_group_inductance(starts: np.ndarray, ends: np.ndarray, axis: int, gmr: float) -> float:
    """Sum of Neumann's M_pq over all pairs of filaments parallel to coordinate ``axis``, H."""
    a, b = starts[:, axis], ends[:, axis]
    sign = np.sign(b - a)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    perp = np.delete(starts, axis, axis=1)
    dist = np.sqrt(((perp[:, None, :] - perp[None, :, :]) ** 2).sum(axis=-1))
    np.fill_diagonal(dist, gmr)

    def prim(u):
        return u * np.arcsinh(u / dist) - np.hypot(u, dist)

    lo_p, hi_p = lo[:, None], hi[:, None]
    lo_q, hi_q = lo[None, :], hi[None, :]
    pair = prim(hi_p - lo_q) - prim(lo_p - lo_q) - prim(hi_p - hi_q) + prim(lo_p - hi_q)
    return float(MU0_OVER_4PI * np.sum(sign[:, None] * sign[None, :] * pair))


@dataclass(frozen=True)
class SquareSolenoid:
    """A square air-core solenoid wound from round wire, as closed square filaments.

    Parameters
    ----------
    core_half_width : float
        Half the side of the square core, m. Paper: 11 mm core, 5.5e-3.
    outer_half_width : float
        Half the side of the square outside, m; > ``core_half_width``. Paper: 11.5e-3.
    height : float
        Axial length, m; the winding spans ``z`` in ``[-height/2, height/2]``.
        Paper: 19e-3.
    wire_diameter : float
        Diameter of the wire, m (AWG 24: 0.5e-3); at most the winding window.
    layers : int or None
        Number of layers; None: as many as fit in ``outer - core`` (12 for the paper).
    turns_per_layer : int or None
        Turns in each layer; None: as many as fit in ``height`` (38 for the paper).
    direction : {"ccw", "cw"}
        Sense of a positive current seen from +z. ``"ccw"``: a positive current gives
        ``B_z > 0`` on the axis (and lifts a magnet below whose moment points up).
    ohm_per_metre : float
        Resistance of the wire at 20 degC, ohm/m (AWG 24: 84.2e-3).
    """

    core_half_width: float = 5.5e-3
    outer_half_width: float = 11.5e-3
    height: float = 19e-3
    wire_diameter: float = 0.5e-3
    layers: int | None = None
    turns_per_layer: int | None = None
    direction: str = "ccw"
    ohm_per_metre: float = AWG24_OHM_PER_M

    def __post_init__(self) -> None:
        core = validate.positive("core_half_width", self.core_half_width)
        outer = validate.positive("outer_half_width", self.outer_half_width)
        if outer <= core:
            raise MaglevError(
                f"outer_half_width must be > core_half_width ({core:g} m); got {outer:g}"
            )
        height = validate.positive("height", self.height)
        window = min(outer - core, height)
        wire = validate.positive("wire_diameter", self.wire_diameter)
        if wire > window:
            raise MaglevError(
                f"wire_diameter must be a finite number in (0, {window:g}] m, the winding "
                f"window; got {self.wire_diameter!r}"
            )
        layers = self._count("layers", self.layers, outer - core, wire, "radial window")
        turns = self._count("turns_per_layer", self.turns_per_layer, height, wire, "height")
        for name, value in (
            ("core_half_width", core),
            ("outer_half_width", outer),
            ("height", height),
            ("wire_diameter", wire),
            ("layers", layers),
            ("turns_per_layer", turns),
            ("direction", validate.one_of("direction", self.direction, ("ccw", "cw"))),
            ("ohm_per_metre", validate.positive("ohm_per_metre", self.ohm_per_metre)),
        ):
            object.__setattr__(self, name, value)

    @staticmethod
    def _count(name: str, value, room: float, wire: float, what: str) -> int:
        if value is None:
            return math.floor(room / wire * (1 + 1e-9))
        count = validate.integer(name, value, minimum=1)
        _fits(name, count, room, wire, what)
        return count

    @classmethod
    def paper(cls) -> SquareSolenoid:
        """The paper's coil: 23 x 23 x 19 mm outside, 11 x 11 mm core, AWG 24, 12 x 38 turns."""
        return cls(layers=12, turns_per_layer=38)

    @property
    def n_turns(self) -> int:
        """Number of turns, ``layers * turns_per_layer``."""
        return self.layers * self.turns_per_layer

    @cached_property
    def turn_half_widths(self) -> np.ndarray:
        """Half-width of each layer's turns, m, shape (layers,)."""
        pitch = (self.outer_half_width - self.core_half_width) / self.layers
        return self.core_half_width + (np.arange(self.layers) + 0.5) * pitch

    @cached_property
    def turn_heights(self) -> np.ndarray:
        """Height z of each turn of a layer, m, shape (turns_per_layer,)."""
        pitch = self.height / self.turns_per_layer
        return -0.5 * self.height + (np.arange(self.turns_per_layer) + 0.5) * pitch

    @cached_property
    def _segments(self) -> tuple[np.ndarray, np.ndarray]:
        corners = np.array([[1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]])
        if self.direction == "cw":
            corners = corners[::-1]
        half, z = np.meshgrid(self.turn_half_widths, self.turn_heights, indexing="ij")
        half, z = half.reshape(-1, 1), z.reshape(-1, 1)
        xy0 = half[:, None, :] * corners[None, :, :]
        xy1 = half[:, None, :] * np.roll(corners, -1, axis=0)[None, :, :]
        zz = np.broadcast_to(z[:, None, :], (half.shape[0], 4, 1))
        starts = np.concatenate([xy0, zz], axis=-1).reshape(-1, 3)
        ends = np.concatenate([xy1, zz], axis=-1).reshape(-1, 3)
        starts.flags.writeable = False
        ends.flags.writeable = False
        return starts, ends

    def segments(self) -> tuple[np.ndarray, np.ndarray]:
        """The filaments for a positive current: ``(starts, ends)``, each (4 n_turns, 3), m.

        Turn by turn, four sides each, current from start to end. Read-only arrays.
        """
        return self._segments

    def field(self, points, current: float) -> np.ndarray:
        """Flux density B at ``points`` (N, 3) or (3,), m, for ``current`` A: (N, 3) or (3,), T."""
        return self.field_and_gradient(points, current, with_gradient=False)[0]

    def field_gradient(self, points, current: float) -> np.ndarray:
        """Jacobian ``G[n, i, j] = dB_i/dx_j`` at ``points``, T/m: (N, 3, 3) or (3, 3)."""
        return self.field_and_gradient(points, current)[1]

    def field_and_gradient(self, points, current: float, with_gradient: bool = True):
        """``(B, G)`` in one pass; G is None unless ``with_gradient``. Shapes as above."""
        current = validate.finite("current", current)
        starts, ends = self._segments
        return field_and_gradient(points, starts, ends, current, with_gradient)

    @property
    def wire_length(self) -> float:
        """Length of wire in the turns, m (8 half-widths per turn; leads not included)."""
        return float(8.0 * self.turns_per_layer * self.turn_half_widths.sum())

    @property
    def resistance(self) -> float:
        """DC resistance at 20 degC, ohm."""
        return self.wire_length * self.ohm_per_metre

    def resistance_at(self, temperature: float) -> float:
        """DC resistance at ``temperature`` degC, ohm (copper, linear in temperature)."""
        t = validate.in_range("temperature", temperature, -200.0, 250.0, "degC")
        return self.resistance * (1.0 + COPPER_ALPHA_20C * (t - 20.0))

    @property
    def wire_gmr(self) -> float:
        """Geometric mean radius of the round wire, ``exp(-1/4) d/2``, m."""
        return math.exp(-0.25) * 0.5 * self.wire_diameter

    @cached_property
    def inductance(self) -> float:
        """Low-frequency self-inductance from the geometry (Neumann sum, see module), H."""
        starts, ends = self._segments
        direction = np.argmax(np.abs(ends - starts), axis=1)
        return sum(
            _axis_group_inductance(
                starts[direction == axis], ends[direction == axis], axis, self.wire_gmr
            )
            for axis in (0, 1)
        )
