"""The filament kernel against closed forms, Magpylib, finite differences and limits."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from magpylib.func import polyline_field

from maglevkit.errors import MaglevError
from maglevkit.magnetics import segment_field, segment_field_gradient

MU0 = 4e-7 * np.pi


def square_loop(a: float, z: float = 0.0):
    """Counter-clockwise square loop of side 2a at height z: (starts, ends), each (4, 3)."""
    c = np.array([[a, -a, z], [a, a, z], [-a, a, z], [-a, -a, z]])
    return c, np.roll(c, -1, axis=0)


def test_square_loop_on_axis_matches_eq1():
    """Eq. (1): B = 2 mu0 i a^2 / (pi (a^2 + l^2) sqrt(2 a^2 + l^2)), to 1e-12 relative."""
    a, i = 8.5e-3, 0.7
    starts, ends = square_loop(a)
    l = np.concatenate([-np.geomspace(1e-6, 1.0, 40), [0.0], np.geomspace(1e-6, 1.0, 40)])
    pts = np.column_stack([np.zeros_like(l), np.zeros_like(l), l])
    b = segment_field(pts, starts, ends, i)
    eq1 = 2 * MU0 * i * a**2 / (np.pi * (a**2 + l**2) * np.sqrt(2 * a**2 + l**2))
    np.testing.assert_allclose(b[:, 2], eq1, rtol=1e-12, atol=0)
    assert np.all(np.abs(b[:, :2]) <= 1e-14 * np.abs(b[:, 2:]))


def _magpylib_field(points, starts, ends, current, chunk=200):
    out = []
    s = starts.shape[0]
    for k in range(0, points.shape[0], chunk):
        p = points[k : k + chunk]
        b = polyline_field(
            "B",
            np.repeat(p, s, axis=0),
            np.tile(starts, (len(p), 1)),
            np.tile(ends, (len(p), 1)),
            current,
        )
        out.append(b.reshape(len(p), s, 3).sum(axis=1))
    return np.concatenate(out)


def test_solenoid_field_matches_magpylib(coil, outside_points):
    """>= 1,000 random points outside the winding: |B - B_magpylib| <= 1e-9 |B|."""
    starts, ends = coil.segments()
    b = coil.field(outside_points, 0.5)
    ref = _magpylib_field(outside_points, starts, ends, 0.5)
    assert outside_points.shape[0] >= 1000
    err = np.linalg.norm(b - ref, axis=1) / np.linalg.norm(ref, axis=1)
    assert err.max() <= 1e-9


def _central_difference(field, pts, h):
    """Fourth-order central difference of ``field`` (N, 3) -> (N, 3, 3)."""
    cols = []
    for e in np.eye(3) * h:
        d = 8 * (field(pts + e) - field(pts - e)) - (field(pts + 2 * e) - field(pts - 2 * e))
        cols.append(d / (12 * h))
    return np.stack(cols, axis=-1)


def test_gradient_matches_central_differences(coil, outside_points):
    pts = outside_points[:200]
    g = coil.field_gradient(pts, 0.5)
    fd = _central_difference(lambda p: coil.field(p, 0.5), pts, 2e-6)
    scale = np.linalg.norm(g, axis=(1, 2))
    assert (np.linalg.norm(g - fd, axis=(1, 2)) / scale).max() <= 1e-7


def test_gradient_is_traceless_and_symmetric_outside_the_winding(coil, outside_points):
    """div B = 0 and curl B = 0 outside the currents, to 1e-9 relative to |G|."""
    g = coil.field_gradient(outside_points, 0.5)
    scale = np.linalg.norm(g, axis=(1, 2))
    assert (np.abs(np.trace(g, axis1=1, axis2=2)) / scale).max() <= 1e-9
    assert (np.linalg.norm(g - g.transpose(0, 2, 1), axis=(1, 2)) / scale).max() <= 1e-9


def test_gradient_of_open_segments_matches_central_differences():
    rng = np.random.default_rng(3)
    starts, ends = rng.normal(size=(6, 3)), rng.normal(size=(6, 3))
    currents = rng.normal(size=6)
    pts = rng.normal(size=(50, 3)) * 2

    def field(p):
        return segment_field(p, starts, ends, currents)

    g = segment_field_gradient(pts, starts, ends, currents)
    fd = _central_difference(field, pts, 1e-4)
    np.testing.assert_allclose(g, fd, rtol=0, atol=1e-7 * np.abs(g).max())
    assert np.abs(np.trace(g, axis1=1, axis2=2)).max() <= 1e-12 * np.abs(g).max()


def test_far_field_is_the_coils_dipole(coil):
    """At distance r the error of the dipole field falls as (size / r)^2."""
    half = coil.turn_half_widths
    moment = 0.5 * coil.turns_per_layer * np.sum((2 * half) ** 2)
    rng = np.random.default_rng(7)
    u = rng.normal(size=(50, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    errors = []
    for r in (0.5, 2.0):
        b = coil.field(r * u, 0.5)
        dip = MU0 / (4 * np.pi * r**3) * (3 * u * (moment * u[:, 2:]) - [0, 0, moment])
        errors.append((np.linalg.norm(b - dip, axis=1) / np.linalg.norm(dip, axis=1)).max())
    assert errors[0] < 2e-3
    assert errors[1] < errors[0] / 12


def test_long_segment_is_an_infinite_wire():
    """A 2 km filament at 1 cm: B = mu0 I / (2 pi rho) to 1e-9, along phi-hat."""
    i, rho = 3.0, 0.01
    b = segment_field([rho, 0.0, 0.3], [[0, 0, -1000.0]], [[0, 0, 1000.0]], [i])
    np.testing.assert_allclose(b, [0.0, MU0 * i / (2 * np.pi * rho), 0.0], rtol=1e-9, atol=0)


def test_finite_segment_matches_the_angle_formula():
    """B = mu0 I / (4 pi rho) (cos theta1 - cos theta2) phi-hat away from the axial line."""
    rng = np.random.default_rng(11)
    pts = rng.normal(size=(300, 3))
    pts[:, :2] += np.sign(pts[:, :2]) * 0.1
    a, b, i = np.array([0.0, 0.0, -0.4]), np.array([0.0, 0.0, 0.9]), 1.7
    rho = np.hypot(pts[:, 0], pts[:, 1])
    cos1 = (pts[:, 2] - a[2]) / np.linalg.norm(pts - a, axis=1)
    cos2 = (pts[:, 2] - b[2]) / np.linalg.norm(pts - b, axis=1)
    mag = MU0 * i / (4 * np.pi * rho) * (cos1 - cos2)
    phi_hat = np.column_stack([-pts[:, 1], pts[:, 0], np.zeros(len(pts))]) / rho[:, None]
    got = segment_field(pts, [a], [b], [i])
    np.testing.assert_allclose(got, mag[:, None] * phi_hat, rtol=0, atol=1e-12 * np.abs(mag).max())


def test_axial_extension_is_exactly_zero_and_accurate_nearby():
    """On the line beyond the segment B = 0; just beside it B is accurate (no lost digits)."""
    a, b = [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]
    assert np.all(segment_field([[0, 0, 2.0], [0, 0, -5.0]], [a], [b], [1.0]) == 0)
    rho, z = 1e-7, 3.0
    got = segment_field([rho, 0.0, z], [a], [b], [1.0])[1]
    # cos1 - cos2 for z >> rho, from the series (1 - rho^2/2z^2) - (1 - rho^2/2(z-1)^2)
    exact = 1e-7 / rho * 0.5 * rho**2 * (1 / (z - 1) ** 2 - 1 / z**2)
    assert got == pytest.approx(exact, rel=1e-9)


def test_points_on_filaments_are_finite_and_get_only_the_other_filaments():
    a = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    b = np.array([[1.0, 0, 0], [1.0, 1.0, 0]])
    on = np.array([[0.0, 0, 0], [0.5, 0, 0], [1.0, 0, 0], [1.0, 0.25, 0], [1.0, 1.0, 0]])
    got = segment_field(on, a, b, 2.0)
    grad = segment_field_gradient(on, a, b, 2.0)
    assert np.all(np.isfinite(got)) and np.all(np.isfinite(grad))
    np.testing.assert_allclose(got[1], segment_field(on[1], a[1:], b[1:], 2.0), rtol=1e-15)
    np.testing.assert_allclose(got[3], segment_field(on[3], a[:1], b[:1], 2.0), rtol=1e-15)


@settings(max_examples=60, deadline=None)
@given(
    arrays(np.float64, (8, 3), elements=st.sampled_from([0.0, 1e-3, -1e-3, 0.5e-3, 2e-3])),
    st.floats(-10, 10),
)
def test_field_is_finite_everywhere_on_a_grid_of_coincidences(pts, current):
    """Points on lines, endpoints and extensions of a lattice of segments: never NaN."""
    grid = np.array([[0.0, 0, 0], [1e-3, 0, 0], [1e-3, 1e-3, 0], [0, 1e-3, 1e-3]])
    starts, ends = grid, np.roll(grid, 1, axis=0)
    g = segment_field_gradient(pts, starts, ends, current)
    b = segment_field(pts, starts, ends, current)
    assert np.all(np.isfinite(b)) and np.all(np.isfinite(g))


def test_zero_length_segment_carries_no_field():
    b = segment_field([[0.1, 0.2, 0.3], [0.0, 0.0, 0.0]], [[0.0, 0, 0]], [[0.0, 0, 0]], 5.0)
    assert np.all(np.abs(b) < 1e-20)


def test_field_is_linear_in_the_currents():
    rng = np.random.default_rng(5)
    s, e, p = rng.normal(size=(5, 3)), rng.normal(size=(5, 3)), rng.normal(size=(9, 3))
    i1, i2 = rng.normal(size=5), rng.normal(size=5)
    np.testing.assert_allclose(
        segment_field(p, s, e, 2 * i1 - i2),
        2 * segment_field(p, s, e, i1) - segment_field(p, s, e, i2),
        rtol=1e-12,
        atol=1e-22,
    )


def test_single_point_gives_single_results():
    s, e = square_loop(0.01)
    assert segment_field([0, 0, 0.01], s, e, 1.0).shape == (3,)
    assert segment_field_gradient([0, 0, 0.01], s, e, 1.0).shape == (3, 3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"points": np.zeros((4, 2))}, r"points must have shape \(N, 3\); got shape \(4, 2\)"),
        ({"points": [[0.0, np.nan, 0.0]]}, "points must hold finite numbers only"),
        ({"points": [[0.0, np.inf, 0.0]]}, "points must hold finite numbers only"),
        ({"starts": np.zeros((4, 4))}, r"starts must have shape \(N, 3\)"),
        ({"ends": np.zeros((3, 3))}, r"ends must have the shape of starts \(4, 3\)"),
        ({"ends": [[np.nan, 0, 0]] * 4}, "ends must hold finite numbers only"),
        ({"currents": np.ones(3)}, r"currents must be a number or have shape \(4,\)"),
        ({"currents": np.nan}, "currents must hold finite numbers only"),
        ({"currents": "a lot"}, "currents must be an array of numbers"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, message):
    s, e = square_loop(0.01)
    args = {"points": [[0.0, 0.0, 0.0]], "starts": s, "ends": e, "currents": 1.0} | kwargs
    for fn in (segment_field, segment_field_gradient):
        with pytest.raises(MaglevError, match=message):
            fn(**args)
