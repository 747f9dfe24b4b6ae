"""Shared fixtures of the magnetics tests: the paper's coil and points outside its winding."""

import numpy as np
import pytest

from maglevkit.magnetics import CylinderMagnet, SquareSolenoid


def outside_winding(coil: SquareSolenoid, points: np.ndarray, margin: float) -> np.ndarray:
    """Mask (N,) of points at least ``margin`` m outside the coil's winding volume."""
    ax = np.maximum(np.abs(points[:, 0]), np.abs(points[:, 1]))
    in_ring = (ax > coil.core_half_width - margin) & (ax < coil.outer_half_width + margin)
    in_height = np.abs(points[:, 2]) < 0.5 * coil.height + margin
    return ~(in_ring & in_height)


@pytest.fixture(scope="session")
def coil() -> SquareSolenoid:
    return SquareSolenoid.paper()


@pytest.fixture(scope="session")
def magnet() -> CylinderMagnet:
    return CylinderMagnet.paper()


@pytest.fixture(scope="session")
def outside_points(coil) -> np.ndarray:
    """1,200 random points in a 60 mm box, each >= 0.1 mm outside the winding, m."""
    rng = np.random.default_rng(20240611)
    pts = rng.uniform(-0.03, 0.03, size=(4000, 3))
    return pts[outside_winding(coil, pts, 1e-4)][:1200]
