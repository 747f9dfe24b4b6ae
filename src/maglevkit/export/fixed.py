"""The fixed-point form of an affine law: Q formats from stated ranges, integer coefficients.

Every quantity is an ``int32`` count of ``2^-f`` of its SI unit (its format ``f``):

* the inputs ``y``, ``r`` (m) within the rig's stops widened by :data:`MARGIN` of the
  span on each side (the export clamps them there), so a noisy reading at a stop passes;
* each state member within the range its own dynamics can reach from those inputs and the
  command limits: the steady state at the centre plus the l1 norm of its response to the
  inputs' half-widths, plus the reset's transient (:func:`ranges`);
* the command (A) within the largest sum its row can make before it is limited.

Each format keeps a factor :data:`HEADROOM` below the word; a copy (``y_prev = y``) and
TDC's stored command take their source's format, so they stay exact. One output of a row is

    out = ((bias + sum_j +-mulhi(x_j ^ 2^31, K_j)) << shift) + sum of exact-one terms,

in ``uint32`` arithmetic (wrapping where a partial sum may, the result fits by its
format), where ``mulhi`` is the high word of the byte products ``a_i b_j``, ``i + j >= 3``
(``maglevkit.export.fixed_c``): 10 of the 16 byte multiplies, in ``(T - 4, T]`` of the
exact ``T = a K / 2^32``. The ``2^31`` offset makes the multiply unsigned; its ``K_j / 2``
is folded into ``bias``, and so is 2 per term, which centres the truncation: each term is
within 2 of its exact value. Exact zeros are dropped and exact ones added, so a law costs
one multiply per coefficient of its state-space that is neither (17 for TDC on the
observer's rate).

:meth:`Row.error` is the derived bound on one update's error of that output against the
double map applied to the same (fixed-point) state: the truncation (<= 2 each), the
coefficients' rounding (<= |x| / 2^33 each), the bias's (1/2), all ``2^shift`` counts, and
the inputs' rounding to their format (half a count times the coefficient).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from maglevkit.errors import MaglevError
from maglevkit.export.affine import AffineLaw

#: Each format leaves this factor between its stated range and the int32 word.
HEADROOM = 2.0
#: The largest int32.
WORD = 2**31 - 1
#: The inputs' range: the rig's stops widened by this fraction of the span on each side.
MARGIN = 0.25
#: The truncated multiply is in (T - 4, T] of the exact T (module docstring); adding half
#: that to each term centres it.
MULHI_ERROR = 2.0
#: Steps of the l1 sums before the responses must have decayed below 1e-15 of their start.
_MAX_STEPS = 200_000


def frac_bits(bound: float) -> int:
    """The format ``f`` for values within ``bound``: the largest with ``HEADROOM bound 2^f``
    within the word."""
    if not bound > 0.0:
        return 30
    return math.floor(math.log2(WORD / (HEADROOM * bound)))


@dataclass(frozen=True)
class Term:
    """One multiplied term of a row: ``sign * mulhi(source ^ 2^31, k)``.

    Attributes
    ----------
    source : str
        A state member, ``"y"`` or ``"r"``.
    coefficient : float
        Its real coefficient in the law's state-space (row unit per source unit).
    k : int
        The unsigned 32-bit integer coefficient.
    sign : int
        +1 or -1.
    exponent : int
        ``coefficient = sign * k * 2^-exponent`` (counts of the source to counts of the row).
    """

    source: str
    coefficient: float
    k: int
    sign: int
    exponent: int


@dataclass(frozen=True)
class Row:
    """How one output (a state member's next value, or the command) is computed.

    Attributes
    ----------
    name : str
        The member, or ``"u"`` for the command.
    frac : int
        Its format.
    shift : int
        The left shift after the multiplied sum.
    bias : int
        The int32 constant of the sum (the row's constant, less the multiplies' offsets).
    constant : float
        The row's constant in SI units.
    terms : tuple of Term
    adds : tuple of str
        The sources added with coefficient exactly 1 in the same format.
    copy : str or None
        For a pure copy (``y_prev = y``): the source, and nothing else is computed.
    input_error : float
        SI units: the inputs' rounding to their formats through this row's coefficients.
    """

    name: str
    frac: int
    shift: int
    bias: int
    constant: float
    terms: tuple[Term, ...]
    adds: tuple[str, ...]
    copy: str | None
    input_error: float

    def error(self) -> float:
        """The derived bound on one update's error of this output, SI units."""
        if self.copy is not None:
            return self.input_error
        counts = len(self.terms) * (MULHI_ERROR + 0.25) + 0.5
        return counts * 2.0 ** (self.shift - self.frac) + self.input_error


@dataclass(frozen=True)
class FixedLaw:
    """The fixed-point form of one law (module docstring).

    Attributes
    ----------
    law : AffineLaw
    fracs : dict of str to int
        The format of each state member, ``"y"`` (and ``"r"``) and ``"u"``.
    ranges : dict of str to float
        The stated bound on each one's magnitude, SI units.
    y_lo, y_hi : float
        m: the inputs' clamp.
    rows : tuple of Row
        The state members' next values, in struct order (the stored command's row is
        the limited command: ``copy="u"``).
    command : Row
        The command before the limits.
    """

    law: AffineLaw
    fracs: dict[str, int]
    ranges: dict[str, float]
    y_lo: float
    y_hi: float
    rows: tuple[Row, ...]
    command: Row

    def q(self, name: str, value: float) -> int:
        """``value`` (SI) in counts of ``name``'s format, rounded to nearest."""
        return int(math.floor(value * 2.0 ** self.fracs[name] + 0.5))

    def u_limits_q(self) -> tuple[int, int]:
        """The command limits in counts of the command's format."""
        return self.q("u", self.law.u_min), self.q("u", self.law.u_max)

    def update_errors(self) -> tuple[float, dict[str, float]]:
        """The derived per-update error bound of the command (A) and of each state member
        (SI): ``(e_u, {member: e})``. The limited command adds half a count of the
        rounded limits; TDC's stored command has the command's."""
        e_u = max(self.command.error(), 0.5 * 2.0 ** -self.fracs["u"])
        out = {}
        for row in self.rows:
            out[row.name] = e_u if row.copy == "u" else row.error()
        return e_u, out


def _l1_ranges(law: AffineLaw, y_lo: float, y_hi: float) -> np.ndarray:
    """The bound on each state member's magnitude (n,), SI (module docstring)."""
    n = len(law.names)
    fb = law.names.index(law.feedback) if law.feedback else None
    own = [k for k in range(n) if k != fb]
    a = law.A[np.ix_(own, own)]
    if np.max(np.abs(np.linalg.eigvals(a)), initial=0.0) >= 1.0:
        raise MaglevError("precision fixed needs a law whose own state dynamics are stable")
    g = np.hstack([law.B[own], law.A[own][:, [fb]] if fb is not None else np.zeros((len(own), 0))])
    centre = [0.5 * (y_lo + y_hi)] * 2 + ([0.5 * (law.u_min + law.u_max)] if fb is not None else [])
    half = [0.5 * (y_hi - y_lo)] * 2 + ([0.5 * (law.u_max - law.u_min)] if fb is not None else [])
    eye = np.eye(len(own))
    steady = np.linalg.solve(eye - a, g @ centre + law.s0[own])
    total, m = np.zeros(len(own)), g.copy()
    transient = np.zeros(len(own))
    starts = []
    for y0 in (y_lo, y_hi):
        x0 = law.reset_offset + law.reset_gain * y0
        w = [y0, y0] + ([x0[fb]] if fb is not None else [])
        starts.append(x0[own] - np.linalg.solve(eye - a, g @ w + law.s0[own]))
    d = np.array(starts).T
    for _ in range(_MAX_STEPS):
        total += np.abs(m) @ half
        transient = np.maximum(transient, np.max(np.abs(d), axis=1))
        if np.max(np.abs(m), initial=0.0) < 1e-15 * max(1.0, np.max(np.abs(g))):
            break
        m, d = a @ m, a @ d
    out = np.zeros(n)
    out[own] = np.abs(steady) + total + transient
    if fb is not None:
        out[fb] = max(abs(law.u_min), abs(law.u_max))
    return out


def _row(
    name: str,
    frac: int,
    coefficients: dict[str, float],
    constant: float,
    fracs: dict[str, int],
) -> Row:
    """One row from its real coefficients by source (module docstring)."""
    nonzero = {s: c for s, c in coefficients.items() if c != 0.0}
    if constant == 0.0 and list(nonzero.values()) == [1.0]:
        (src,) = nonzero
        if fracs[src] == frac:  # exact, but for an input's rounding to its format
            rounding = 0.5 * 2.0**-frac if src in ("y", "r") else 0.0
            return Row(name, frac, 0, 0, 0.0, (), (), src, rounding)
    adds = tuple(s for s, c in coefficients.items() if c == 1.0 and fracs[s] == frac)
    mult = {s: c for s, c in coefficients.items() if c != 0.0 and s not in adds}
    scaled = {s: c * 2.0 ** (frac - fracs[s]) for s, c in mult.items()}
    shift = max(0, max((math.floor(math.log2(abs(c))) + 1 for c in scaled.values()), default=0))
    while True:
        ks = {s: round(abs(c) * 2.0 ** (32 - shift)) for s, c in scaled.items()}
        if all(k < 2**32 for k in ks.values()):
            break
        shift += 1
    terms = tuple(
        Term(s, mult[s], ks[s], 1 if mult[s] > 0 else -1, 32 - shift + frac - fracs[s])
        for s in mult
        if ks[s] > 0
    )
    dropped = sum(abs(mult[s]) * WORD * 2.0 ** -fracs[s] for s in mult if ks[s] == 0)
    offset = sum(t.sign * (t.k / 2.0 - MULHI_ERROR) for t in terms)
    bias = math.floor(constant * 2.0 ** (frac - shift) - offset + 0.5)
    if not -(2**31) <= bias < 2**31:
        bias = (bias + 2**31) % 2**32 - 2**31  # the sum wraps in uint32 arithmetic
    inputs = sum(0.5 * abs(coefficients.get(s, 0.0)) * 2.0 ** -fracs[s] for s in ("y", "r"))
    return Row(name, frac, shift, bias, constant, terms, adds, None, inputs + dropped)


def fixed_law(law: AffineLaw, stops: tuple[float, float]) -> FixedLaw:
    """The fixed-point form of ``law`` for positions between the rig's ``stops`` (m)."""
    if not (math.isfinite(law.u_min) and math.isfinite(law.u_max)):
        raise MaglevError(
            "precision fixed needs finite command limits (a rig whose amplifier saturates); "
            f"got [{law.u_min:g}, {law.u_max:g}] A"
        )
    span = stops[1] - stops[0]
    y_lo, y_hi = stops[0] - MARGIN * span, stops[1] + MARGIN * span
    y_max = max(abs(y_lo), abs(y_hi))
    state_range = _l1_ranges(law, y_lo, y_hi)
    ranges: dict[str, Any] = {"y": y_max, "r": y_max}
    ranges.update(zip(law.names, state_range, strict=True))
    sources = [*law.names, "y", "r"]

    def row_sum(a_row: np.ndarray, b_row: np.ndarray, constant: float) -> float:
        mags = np.array([ranges[s] for s in sources])
        return float(np.abs(np.concatenate([a_row, b_row])) @ mags + abs(constant))

    bounds = {
        n: max(ranges[n], row_sum(law.A[i], law.B[i], law.s0[i])) for i, n in enumerate(law.names)
    }
    bounds["u"] = row_sum(law.C, law.D, law.u0)
    fracs = {"y": frac_bits(y_max), "r": frac_bits(y_max), "u": frac_bits(bounds["u"])}
    for i, n in enumerate(law.names):
        fracs[n] = frac_bits(bounds[n])
        row = np.concatenate([law.A[i], law.B[i]])
        nonzero = {s: c for s, c in zip(sources, row, strict=True) if c}
        if law.s0[i] == 0.0 and list(nonzero.values()) == [1.0] and set(nonzero) <= {"y", "r"}:
            fracs[n] = fracs[next(iter(nonzero))]  # a copy of an input stays exact
    if law.feedback is not None:
        fracs[law.feedback] = fracs["u"]
    rows = []
    for i, n in enumerate(law.names):
        if n == law.feedback:
            rows.append(Row(n, fracs[n], 0, 0, 0.0, (), (), "u", 0.0))
            continue
        coefficients = dict(zip(sources, np.concatenate([law.A[i], law.B[i]]), strict=True))
        rows.append(_row(n, fracs[n], coefficients, float(law.s0[i]), fracs))
    command = _row(
        "u",
        fracs["u"],
        dict(zip(sources, np.concatenate([law.C, law.D]), strict=True)),
        law.u0,
        fracs,
    )
    if command.copy is not None:
        raise MaglevError("a command that only copies an input has no fixed-point form")
    ranges = {**bounds, "y": y_max, "r": y_max}
    return FixedLaw(law, fracs, ranges, y_lo, y_hi, tuple(rows), command)
