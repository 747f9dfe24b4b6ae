"""Force and torque on the magnet: Magpylib, refinement, symmetry, linearity, bad input."""

import magpylib as magpy
import numpy as np
import pytest

from maglevkit.errors import MaglevError
from maglevkit.magnetics import (
    CylinderMagnet,
    axial_force_per_amp,
    centres_on_axis,
    magnet_force,
)

REST = -0.017  # the magnet's centre at rest: top face 5 mm below the coil (z = -14.5 mm)


def _magpylib_coil(coil, current):
    starts, _ = coil.segments()
    turns = starts.reshape(-1, 4, 3)
    return [magpy.current.Polyline(current=current, vertices=np.vstack([t, t[:1]])) for t in turns]


def test_force_and_torque_match_magpylib(coil):
    """Paper's coil and magnet, tilted so the torque is not zero; magpylib getFT, mesh 200."""
    axis = np.array([0.3, 0.0, 1.0]) / np.hypot(0.3, 1.0)
    ours = CylinderMagnet.paper(axis=tuple(axis), resolution=8)
    centres = np.array([[0.0, 0.0, REST], [3e-3, -2e-3, -0.02]])
    f, t = magnet_force(coil, ours, centres, 0.5)
    rot = _rotation_to(axis)
    cyl = magpy.magnet.Cylinder(
        dimension=(10e-3, 5e-3),
        magnetization=(0, 0, ours.magnetization),
        position=centres,
        orientation=rot,
    )
    f_ref, t_ref = magpy.getFT(_magpylib_coil(coil, 0.5), cyl, meshing=200)
    f_ref, t_ref = f_ref.sum(axis=0), t_ref.sum(axis=0)
    scale_f = np.linalg.norm(f_ref, axis=1, keepdims=True)
    scale_t = np.linalg.norm(t_ref, axis=1, keepdims=True)
    assert np.all(np.abs(f - f_ref) <= 2e-3 * scale_f)
    assert np.all(np.abs(t - t_ref) <= 2e-3 * scale_t)


def _rotation_to(axis):
    from scipy.spatial.transform import Rotation

    return Rotation.align_vectors([axis], [[0.0, 0.0, 1.0]])[0]


def test_refining_the_cloud_converges_at_second_order(coil):
    """Doubling the resolution cuts the error about fourfold (midpoint rule, h^2)."""
    centre = [1e-3, 0.0, REST]
    forces = {
        n: magnet_force(coil, CylinderMagnet.paper(resolution=n), centre, 0.5)[0]
        for n in (2, 4, 8, 16)
    }
    limit = (4 * forces[16] - forces[8]) / 3
    errors = [np.linalg.norm(forces[n] - limit) / np.linalg.norm(limit) for n in (2, 4, 8)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] / errors[1] > 3 and errors[1] / errors[2] > 3
    assert errors[1] < 1e-3


def test_single_dipole_is_eq2_at_the_centre(coil):
    """resolution=1: one dipole at the centre, F = (m . grad) B, T = m x B."""
    m = CylinderMagnet.paper(resolution=1, axis=(1.0, 0.0, 1.0))
    centre = np.array([2e-3, 1e-3, REST])
    f, t = magnet_force(coil, m, centre, 0.5)
    g = coil.field_gradient(centre, 0.5)
    b = coil.field(centre, 0.5)
    np.testing.assert_allclose(f, g @ m.moment_vector, rtol=1e-13)
    np.testing.assert_allclose(t, np.cross(m.moment_vector, b), rtol=1e-13)


def test_positive_current_lifts_and_centres_the_magnet(coil, magnet):
    f, t = magnet_force(coil, magnet, [[0.0, 0.0, REST], [3e-3, 0.0, REST], [0, -3e-3, REST]], 0.5)
    assert np.all(f[:, 2] > 0)
    assert f[1, 0] < 0 and f[2, 1] > 0
    assert np.abs(f[0, :2]).max() < 1e-12 * f[0, 2]
    assert np.abs(t[0]).max() < 1e-12 * f[0, 2] * 1e-3


def test_force_is_linear_in_current(coil, magnet):
    centres = np.array([[1e-3, 2e-3, -0.02], [0, 0, -0.03]])
    f1, t1 = magnet_force(coil, magnet, centres, 1.0)
    f2, t2 = magnet_force(coil, magnet, centres, -0.35)
    np.testing.assert_allclose(f2, -0.35 * f1, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(t2, -0.35 * t1, rtol=1e-12, atol=1e-20)


def test_axial_force_per_amp_is_the_on_axis_force_per_amp(coil):
    gaps = np.linspace(0.0, 10e-3, 11)
    for axis in ((0, 0, 1), (0, 0, -1), (1, 0, 0)):
        m = CylinderMagnet.paper(axis=axis, resolution=3)
        phi = axial_force_per_amp(coil, m, gaps)
        f, _ = magnet_force(coil, m, centres_on_axis(coil, m, gaps), 0.5)
        np.testing.assert_allclose(0.5 * phi, f[:, 2], rtol=1e-12, atol=1e-15)
    phi = axial_force_per_amp(coil, CylinderMagnet.paper(), gaps)
    assert np.all(phi > 0) and np.all(np.diff(phi) < 0)


def test_centres_on_axis_put_the_top_face_at_the_gap(coil, magnet):
    np.testing.assert_allclose(centres_on_axis(coil, magnet, [5e-3]), [[0, 0, REST]], atol=1e-15)


def test_magnet_inside_the_winding_is_finite(coil, magnet):
    f, t = magnet_force(coil, magnet, [[8e-3, 0.0, 0.0], [0, 0, 0]], 0.5)
    assert np.all(np.isfinite(f)) and np.all(np.isfinite(t))


def test_shapes(coil, magnet):
    f, t = magnet_force(coil, magnet, [0.0, 0.0, REST], 0.5)
    assert f.shape == t.shape == (3,)
    assert axial_force_per_amp(coil, magnet, 5e-3).shape == (1,)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda c, m: magnet_force(c, m, [[0, 0, np.nan]], 0.5), "centres must hold finite"),
        (lambda c, m: magnet_force(c, m, np.zeros((2, 2)), 0.5), r"centres must have shape"),
        (lambda c, m: magnet_force(c, m, [0, 0, -0.02], np.inf), "current must be a finite"),
        (lambda c, m: axial_force_per_amp(c, m, [-1e-3]), r"gaps must be >= 0 m"),
        (lambda c, m: axial_force_per_amp(c, m, [[1e-3]]), r"gaps must have shape \(G,\)"),
        (lambda c, m: axial_force_per_amp(c, m, [np.nan]), "gaps must hold finite numbers"),
    ],
)
def test_bad_force_input_names_the_parameter(coil, magnet, call, message):
    with pytest.raises(MaglevError, match=message):
        call(coil, magnet)


def test_chunked_evaluation_gives_the_same_result(coil, monkeypatch):
    from maglevkit.magnetics import forces

    m = CylinderMagnet.paper(resolution=2)
    centres = np.column_stack([np.linspace(0, 4e-3, 7), np.zeros(7), np.linspace(-0.02, -0.03, 7)])
    whole = magnet_force(coil, m, centres, 0.5)
    phi = axial_force_per_amp(coil, m, np.linspace(0, 5e-3, 7))
    monkeypatch.setattr(forces, "MAX_POINTS", 40)
    assert len(forces._chunks(7, m.cloud()[0].shape[0])) == 4
    for a, b in zip(magnet_force(coil, m, centres, 0.5), whole, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(
        axial_force_per_amp(coil, m, np.linspace(0, 5e-3, 7)), phi, rtol=1e-14
    )
