"""The dipole cloud: exact total moment, symmetry, orientation, bad input."""

import math

import numpy as np
import pytest

from maglevkit.errors import MaglevError
from maglevkit.magnetics import CylinderMagnet


@pytest.mark.parametrize("resolution", [1, 2, 3, 5, 8, 13])
def test_cloud_total_moment_is_exact_at_any_resolution(resolution):
    m = CylinderMagnet.paper(resolution=resolution)
    offsets, moments = m.cloud()
    np.testing.assert_allclose(moments.sum(axis=0), [0.0, 0.0, 0.2243], rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(moments[:, 2] @ offsets, 0.0, atol=1e-17)
    rings = 1 + sum(4 * math.ceil(1.5 * k) for k in range(1, resolution))
    assert offsets.shape == (rings * resolution, 3)
    assert np.hypot(offsets[:, 0], offsets[:, 1]).max() < 5e-3
    assert np.abs(offsets[:, 2]).max() < 2.5e-3


def test_cloud_has_the_coils_quarter_turn_symmetry():
    offsets, moments = CylinderMagnet.paper(resolution=5).cloud()
    turned = offsets @ np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]).T
    key = np.round(offsets / 1e-9).astype(int)
    assert {tuple(k) for k in np.round(turned / 1e-9).astype(int)} == {tuple(k) for k in key}


def test_br_moment_and_magnetization():
    m = CylinderMagnet.paper(source="br")
    volume = math.pi * 0.005**2 * 0.005
    assert m.moment == pytest.approx(0.321 * volume / (4e-7 * math.pi))
    assert m.moment == pytest.approx(0.1003, rel=1e-3)
    assert m.br == pytest.approx(0.321)
    stated = CylinderMagnet.paper()
    assert stated.moment == 0.2243
    assert stated.magnetization == pytest.approx(0.2243 / volume)


def test_axis_turns_the_cylinder_and_its_moment():
    m = CylinderMagnet.paper(axis=(2.0, 0.0, 0.0), resolution=4)
    offsets, moments = m.cloud()
    assert m.axis == (1.0, 0.0, 0.0)
    np.testing.assert_allclose(moments.sum(axis=0), [0.2243, 0.0, 0.0], rtol=1e-13, atol=1e-16)
    assert np.abs(offsets[:, 0]).max() < 2.5e-3
    assert np.hypot(offsets[:, 1], offsets[:, 2]).max() < 5e-3
    assert m.half_extent_z == pytest.approx(5e-3)
    down = CylinderMagnet.paper(axis=(0, 0, -1))
    np.testing.assert_allclose(down.moment_vector, [0, 0, -0.2243])
    assert down.half_extent_z == pytest.approx(2.5e-3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"diameter": 0}, r"^diameter must be a finite number > 0; got 0"),
        ({"height": -5e-3}, r"^height must be a finite number > 0; got -0.005"),
        ({"moment": 0.0}, r"^moment must be a finite number > 0; got 0.0"),
        ({"moment": float("inf")}, r"^moment must be a finite number > 0; got inf"),
        ({"axis": (0, 0, 0)}, r"^axis must be a non-zero vector"),
        ({"axis": (0, np.nan, 1)}, r"^axis must hold finite numbers only"),
        ({"axis": (0, 1)}, r"^axis must have shape \(3\); got shape \(2,\)"),
        ({"resolution": 0}, r"^resolution must be a whole number >= 1; got 0"),
        ({"resolution": 65}, r"^resolution must be a whole number from 1 to 64; got 65"),
        ({"resolution": 2.5}, r"^resolution must be a whole number >= 1; got 2.5"),
    ],
)
def test_bad_magnet_names_the_parameter(kwargs, message):
    with pytest.raises(MaglevError, match=message):
        CylinderMagnet(**kwargs)


def test_bad_br_and_source():
    with pytest.raises(MaglevError, match=r"^br must be a finite number > 0; got -1"):
        CylinderMagnet.from_br(10e-3, 5e-3, -1)
    with pytest.raises(MaglevError, match=r"^source must be one of 'stated', 'br'; got 'x'"):
        CylinderMagnet.paper(source="x")
