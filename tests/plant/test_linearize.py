"""rig.linearize against the paper's printed numbers (sec. 3.2, eq. 5-7)."""

import control
import numpy as np
import pytest

from maglevkit.control.design import plant_statespace
from maglevkit.errors import MaglevError
from maglevkit.plant import Rig


@pytest.fixture(scope="module")
def paper():
    return Rig.paper()


def test_equilibrium_current_and_force_current_coefficient(paper):
    lin = paper.linearize(1e-3)
    assert round(lin.i0, 3) == 0.304  # paper: 0.304 A
    assert round(lin.i0, 4) == 0.3042  # NOTES.md: 0.3042 A from eq. (3)
    assert round(lin.K_i, 4) == 0.2367  # N/A
    assert round(lin.b, 2) == 32.25  # m/(s^2 A)


def test_paper_stiffness_is_evaluated_at_the_rounded_current(paper):
    # The paper's K_z = 11.5954 N/m and K_z/m = 1579.75 are eq. (3) at i0 = 0.304 A.
    lin = paper.linearize(1e-3, i0=0.304)
    assert round(lin.K_z, 4) == 11.5954
    assert round(lin.a, 2) == 1579.75
    assert round(lin.K_i, 4) == 0.2367
    assert round(lin.b, 2) == 32.25
    # At the exact equilibrium current the stiffness is slightly larger.
    assert round(paper.linearize(1e-3).K_z, 4) == 11.6038


def test_plant_statespace_is_the_double_integrator_with_negative_spring(paper):
    lin = paper.linearize(1.5e-3)
    sys = plant_statespace(lin.a, lin.b)
    assert isinstance(sys, control.StateSpace)
    np.testing.assert_array_equal(sys.A, [[0.0, 1.0], [lin.a, 0.0]])
    np.testing.assert_array_equal(sys.B, [[0.0], [lin.b]])
    np.testing.assert_array_equal(sys.C, [[1.0, 0.0]])
    np.testing.assert_allclose(sorted(sys.poles().real), [-np.sqrt(lin.a), np.sqrt(lin.a)])
    np.testing.assert_allclose(sorted(lin.poles.real), sorted(sys.poles().real))


def test_equilibrium_current_balances_the_weight(paper):
    z = np.linspace(0.0, 4e-3, 9)
    i = paper.equilibrium_current(z)
    np.testing.assert_allclose(paper.force_law.force(z, i), paper.mass * paper.gravity, rtol=1e-14)
    assert np.all(np.diff(i) < 0)  # less current nearer the solenoid


def test_linear_law_reproduces_its_linearization_exactly():
    rig = Rig.paper().with_(**{"force.law": "linear", "force.linear_z0": 1.2e-3})
    exp = Rig.paper().linearize(1.2e-3)
    lin = rig.linearize(1.2e-3)
    assert lin == exp
    z = np.array([0.0, 1.2e-3, 3e-3])
    i = np.array([0.1, exp.i0, 0.5])
    expected = rig.mass * rig.gravity + exp.K_z * (z - exp.z0) + exp.K_i * (i - exp.i0)
    np.testing.assert_allclose(rig.force_law.force(z, i), expected, rtol=1e-15)


def test_linearize_rejects_bad_points(paper):
    with pytest.raises(MaglevError, match="z0 must be a finite number"):
        paper.linearize(float("nan"))
    with pytest.raises(MaglevError, match="i0 must be a finite number"):
        paper.linearize(1e-3, i0="x")
