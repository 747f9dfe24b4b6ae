"""The paper rig's numbers carried to another rig: one map of positions, lengths and masses.

``maglev reproduce --rig`` (:meth:`maglevkit.experiments.paper.Plan.for_rig`) and ``maglev
compare --rig`` (:meth:`maglevkit.experiments.compare.Battery.for_rig`) state their tests in
the paper's numbers (set-points about its 1 mm design point, its 3 mm spike, its 2.2 g), and
the gain schedule its default span (0.5-2.5 mm, :class:`maglevkit.control.design.Specs`);
each maps them with :class:`RigMap`, so all follow a rig the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from maglevkit.plant.rig import Rig


@dataclass(frozen=True)
class RigMap:
    """A position z becomes ``z0 + scale (z - anchor)``; lengths scale by ``scale``,
    masses by ``mass_ratio``, impulses by both (the paper's velocity change, in the rig's
    lengths); times are kept. Mapped positions are rounded to 1 nm.

    Attributes
    ----------
    anchor, z0 : float
        The paper's design point and the rig's ``design_z0``, m.
    scale : float
        The largest scale that keeps the paper's room on each side of its design point
        inside the rig's stops: ``min((z0 - zmin') / (anchor - zmin), (zmax' - z0) /
        (zmax - anchor))``.
    mass_ratio : float
        The rig's mass over the paper's.
    """

    anchor: float
    z0: float
    scale: float
    mass_ratio: float

    @classmethod
    def to(cls, rig: Any, anchor: float | None = None, z0: float | None = None) -> RigMap:
        """The map from the paper's rig to ``rig``, about ``anchor`` m (default the paper's
        ``design_z0``, 1 mm) and the rig's design point ``z0`` m (default its
        ``design_z0``)."""
        paper = Rig.paper()
        a = float(paper.design_z0) if anchor is None else float(anchor)
        z0 = float(rig.design_z0 if z0 is None else z0)
        scale = min((z0 - rig.stops.z_min) / (paper.design_z0 - paper.stops.z_min),
                    (rig.stops.z_max - z0) / (paper.stops.z_max - paper.design_z0))
        return cls(a, z0, float(scale), float(rig.mass) / paper.mass)

    @property
    def identity(self) -> bool:
        """Whether the map changes nothing (the paper's rig)."""
        return self.scale == 1.0 and self.mass_ratio == 1.0 and self.z0 == self.anchor

    def position(self, z: float) -> float:
        """The rig's position of the paper's ``z``, m."""
        return round(self.z0 + self.scale * (float(z) - self.anchor), 9)

    def positions(self, zs: Sequence[float]) -> tuple[float, ...]:
        """:meth:`position` of each of ``zs``."""
        return tuple(self.position(z) for z in zs)

    def sweep(self, zs: Sequence[float]) -> tuple[float, ...]:
        """An increasing sweep ``zs`` (m) mapped end to end, evenly, with its number of
        points or more, so that they stay no farther apart than the paper's; of those
        counts the smallest (up to ten times it) that keeps the design point on the grid
        when the paper's sweep has its anchor (the range is anchored there)."""
        z = np.asarray(zs, dtype=float)
        n = max(z.size - 1, int(np.ceil(self.scale * (z.size - 1) - 1e-9)))
        at = (self.anchor - z[0]) / (z[-1] - z[0])  # the anchor's place in the sweep
        if np.any(np.abs(z - self.anchor) < 1e-12):
            n = next((k for k in range(n, 10 * n + 1) if abs(at * k - round(at * k)) < 1e-6),
                     n)
        ends = np.linspace(self.position(z[0]), self.position(z[-1]), n + 1)
        return tuple(round(float(v), 9) for v in ends)

    def length(self, x: float) -> float:
        """A length (a spike, a band), m; a velocity too, m/s (times are kept)."""
        return float(x) * self.scale

    def mass(self, m: float) -> float:
        """An added mass, kg."""
        return float(m) * self.mass_ratio

    def impulse(self, p: float) -> float:
        """A force impulse, N s."""
        return float(p) * self.mass_ratio * self.scale

    def hold(self, rule: Any) -> Any:
        """A hold rule (:class:`~maglevkit.experiments.paper.HoldRule`) with its bands
        scaled."""
        return replace(rule, band=self.length(rule.band), steady_band=self.length(rule.steady_band))
