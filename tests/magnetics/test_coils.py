"""The square solenoid: geometry, field direction, resistance, inductance, bad input."""

import math

import numpy as np
import pytest

from maglevkit.errors import MaglevError
from maglevkit.magnetics import SquareSolenoid, segment_field

MU0 = 4e-7 * math.pi


def test_paper_winding(coil):
    assert (coil.layers, coil.turns_per_layer, coil.n_turns) == (12, 38, 456)
    assert coil.wire_length == pytest.approx(31.008, rel=1e-12)
    assert coil.resistance == pytest.approx(31.008 * 84.2e-3, rel=1e-12)
    starts, ends = coil.segments()
    assert starts.shape == ends.shape == (4 * 456, 3)
    assert np.abs(starts[:, :2]).max() == pytest.approx(11.25e-3)
    assert np.abs(starts[:, :2]).min() == pytest.approx(5.75e-3)
    assert np.abs(starts[:, 2]).max() == pytest.approx(9.25e-3)


def test_default_counts_are_as_many_as_fit():
    assert SquareSolenoid() == SquareSolenoid.paper()
    loose = SquareSolenoid(layers=6, turns_per_layer=19)
    assert loose.n_turns == 114
    assert np.diff(loose.turn_heights) == pytest.approx(np.full(18, 1e-3))


def test_positive_current_points_the_axial_field_up(coil):
    z = np.linspace(-0.05, 0.05, 11)
    b = coil.field(np.column_stack([0 * z, 0 * z, z]), 0.5)
    assert np.all(b[:, 2] > 0)
    cw = SquareSolenoid(direction="cw")
    point = [2e-3, 1e-3, -0.017]
    np.testing.assert_allclose(cw.field(point, 0.5), -coil.field(point, 0.5), rtol=1e-13)


def test_centre_field_is_the_sum_of_eq1_over_the_turns(coil):
    a = coil.turn_half_widths[:, None]
    l = coil.turn_heights[None, :]
    eq1 = 2 * MU0 * 0.5 * a**2 / (np.pi * (a**2 + l**2) * np.sqrt(2 * a**2 + l**2))
    assert coil.field([0.0, 0.0, 0.0], 0.5)[2] == pytest.approx(eq1.sum(), rel=1e-12)


def test_resistance_at_temperature(coil):
    assert coil.resistance_at(20.0) == pytest.approx(coil.resistance)
    assert coil.resistance_at(45.0) == pytest.approx(coil.resistance * (1 + 3.93e-3 * 25))


def test_single_square_loop_inductance_matches_grover():
    """L = (2 mu0 a / pi)(ln(a / r) - 0.524) for side a, thin round wire of radius r."""
    side, wire = 0.1, 2e-4
    loop = SquareSolenoid(
        core_half_width=0.5 * (side - wire),
        outer_half_width=0.5 * (side + wire),
        height=wire,
        wire_diameter=wire,
    )
    assert loop.n_turns == 1
    grover = 2 * MU0 * side / math.pi * (math.log(side / (wire / 2)) - 0.524)
    assert loop.inductance == pytest.approx(grover, rel=2e-4)


def _flux_through_square(starts, ends, half, z, nodes=160):
    """Flux of the filaments' B_z through the square |x|, |y| <= half at height z (Gauss)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    x, w = x * half, w * half
    gx, gy = np.meshgrid(x, x, indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])
    bz = segment_field(pts, starts, ends, 1.0)[:, 2]
    return float(bz @ np.outer(w, w).ravel())


def test_mutual_inductance_of_two_turns_matches_their_flux_linkage():
    """(L_2turns - 2 L_1turn) / 2 = M = flux of one turn through the other per ampere."""
    common = {"core_half_width": 9.5e-3, "outer_half_width": 10.5e-3, "wire_diameter": 1e-3}
    two = SquareSolenoid(height=10e-3, layers=1, turns_per_layer=2, **common)
    one = SquareSolenoid(height=5e-3, layers=1, turns_per_layer=1, **common)
    mutual = 0.5 * (two.inductance - 2 * one.inductance)
    starts, ends = two.segments()
    flux = _flux_through_square(starts[:4], ends[:4], 10e-3, two.turn_heights[1])
    assert mutual == pytest.approx(flux, rel=1e-6)


def test_paper_coil_inductance_matches_wheelers_multilayer_formula(coil):
    """Wheeler (1928): L = 31.6 N^2 r^2 / (6 r + 9 l + 10 c) uH (r, l, c in m), for the
    round coil of equal turn area (mean radius r, depth c); good to about 1 % here."""
    mean_half = coil.turn_half_widths.mean()
    r = 2 * mean_half / math.sqrt(math.pi)
    depth = 2 * (coil.outer_half_width - coil.core_half_width) / math.sqrt(math.pi)
    wheeler = 31.6e-6 * coil.n_turns**2 * r**2 / (6 * r + 9 * coil.height + 10 * depth)
    assert coil.inductance == pytest.approx(wheeler, rel=0.03)
    assert 1.9e-3 < coil.inductance < 2.2e-3


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"core_half_width": 0.0}, r"^core_half_width must be a finite number > 0; got 0.0"),
        ({"outer_half_width": -1.0}, r"^outer_half_width must be a finite number > 0"),
        ({"height": float("nan")}, r"^height must be a finite number > 0; got nan"),
        ({"height": -0.019}, r"^height must be a finite number > 0; got -0.019"),
        ({"wire_diameter": 0.0}, r"^wire_diameter must be a finite number > 0"),
        ({"core_half_width": 12e-3}, r"^outer_half_width must be > core_half_width"),
        ({"core_half_width": 11.5e-3}, r"^outer_half_width must be > core_half_width"),
        ({"wire_diameter": 7e-3}, r"^wire_diameter must be .* the winding window; got 0.007"),
        ({"layers": 0}, r"^layers must be a whole number >= 1; got 0"),
        ({"turns_per_layer": 0}, r"^turns_per_layer must be a whole number >= 1; got 0"),
        ({"layers": 2.5}, r"^layers must be a whole number >= 1; got 2.5"),
        ({"layers": 13}, r"^layers must be a whole number from 1 to 12 .*; got 13"),
        ({"turns_per_layer": 39}, r"^turns_per_layer must be a whole number from 1 to 38"),
        ({"direction": "up"}, r"^direction must be one of 'ccw', 'cw'; got 'up'"),
        ({"ohm_per_metre": -1}, r"^ohm_per_metre must be a finite number > 0"),
    ],
)
def test_bad_geometry_names_the_parameter(kwargs, message):
    with pytest.raises(MaglevError, match=message):
        SquareSolenoid(**kwargs)


def test_bad_field_input(coil):
    with pytest.raises(MaglevError, match="current must be a finite number; got nan"):
        coil.field([0.0, 0.0, 0.0], float("nan"))
    with pytest.raises(MaglevError, match=r"points must have shape \(N, 3\)"):
        coil.field_gradient(np.zeros((2, 3, 1)), 1.0)
    with pytest.raises(MaglevError, match="temperature must be a finite number in"):
        coil.resistance_at(1e4)
