"""Force laws: eq. (3) and the theoretical table, derivatives and the kernel behind them."""

import numpy as np
import pytest

from maglevkit.magnetics.coils import SquareSolenoid
from maglevkit.magnetics.forces import axial_force_per_amp
from maglevkit.magnetics.magnets import CylinderMagnet
from maglevkit.plant import Rig, kernels

Z = np.linspace(0.0, 4.5e-3, 10)
I = np.linspace(-0.2, 1.0, 10)


def eq3(z, i, h=5e-3):
    """Eq. (3) as printed, an independent transcription."""
    gap = h - z
    return 0.01786 * i / (0.04161 + 4.7638 * gap + 924.5454 * gap**2)


@pytest.fixture(scope="module")
def theoretical():
    return Rig.paper().with_(**{"force.law": "theoretical"})


def test_experimental_law_is_eq3():
    law = Rig.paper().force_law
    np.testing.assert_allclose(law.force(Z, I), eq3(Z, I), rtol=1e-14)
    assert isinstance(law.force(1e-3, 0.3), float)
    assert law.force(Z[:, None], I[None, :]).shape == (10, 10)


@pytest.mark.parametrize("law", ["experimental", "theoretical", "linear"])
def test_derivatives_match_central_differences(law, theoretical):
    rig = theoretical if law == "theoretical" else Rig.paper().with_(**{"force.law": law})
    f = rig.force_law
    z = np.linspace(0.2e-3, 4.7e-3, 23)
    i = np.full_like(z, 0.4)
    dz, di = 1e-7, 1e-4
    fd_z = (f.force(z + dz, i) - f.force(z - dz, i)) / (2 * dz)
    fd_i = (f.force(z, i + di) - f.force(z, i - di)) / (2 * di)
    np.testing.assert_allclose(f.dforce_dz(z, i), fd_z, rtol=1e-6)
    np.testing.assert_allclose(f.dforce_di(z, i), fd_i, rtol=1e-9)


def test_theoretical_table_matches_the_magnetics_between_nodes(theoretical):
    gaps = np.array([0.3e-3, 1.51e-3, 2.77e-3, 4.03e-3])
    phi = axial_force_per_amp(SquareSolenoid.paper(), CylinderMagnet.paper(), gaps)
    got = theoretical.force_law.force(theoretical.h - gaps, 1.0)
    np.testing.assert_allclose(got, phi, rtol=1e-6)


def test_theoretical_law_is_smooth_and_extrapolates_linearly(theoretical):
    f = theoretical.force_law
    z = np.linspace(-1e-3, 6e-3, 701)  # beyond both ends of the table
    slope = f.dforce_dz(z, 1.0)
    assert np.all(np.isfinite(slope))
    assert np.max(np.abs(np.diff(slope))) < 1e-2 * np.max(np.abs(slope))


def test_numpy_api_equals_the_scalar_kernel():
    rig = Rig.paper()
    pp = rig.plant_params()
    law = rig.force_law
    for z, i in zip(Z, I, strict=True):
        assert kernels.force(pp, z, i) == (
            law.force(z, i), law.dforce_dz(z, i), law.dforce_di(z, i)
        )
