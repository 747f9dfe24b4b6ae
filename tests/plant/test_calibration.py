"""The lift-off calibration experiment recovers eq. (3)'s coefficients."""

import numpy as np
import pytest

from maglevkit.errors import MaglevError
from maglevkit.plant import fit_liftoff, liftoff_current


def test_fit_recovers_known_coefficients_from_noisy_data():
    rng = np.random.default_rng(7)
    true = {"C": 0.01786, "c0": 0.04161, "c1": 4.7638, "c2": 924.5454}
    gap = np.repeat(np.linspace(2e-3, 8e-3, 13), 5)  # 13 gaps x 5 weights
    weight = np.tile(np.linspace(0.03, 0.12, 5), 13)  # N
    current = liftoff_current(gap, weight, **true)
    noisy = current + rng.normal(0.0, 2e-3, current.size)  # 2 mA reading noise
    fit = fit_liftoff(gap, weight, noisy)
    # Tolerance: 3 % of each coefficient; the fitted law within 0.5 % over the range.
    for name in ("c0", "c1", "c2"):
        assert getattr(fit, name) == pytest.approx(true[name], rel=0.03)
    refit = liftoff_current(gap, weight, **fit.coefficients())
    np.testing.assert_allclose(refit, current, rtol=5e-3)
    assert fit.residual_rms == pytest.approx(2e-3, rel=0.3)
    assert np.all(fit.stderr > 0)


def test_noise_free_data_give_the_coefficients_exactly():
    gap = np.array([1e-3, 2e-3, 3e-3, 4e-3, 5e-3])
    weight = np.array([0.05, 0.07, 0.05, 0.09, 0.072])
    fit = fit_liftoff(gap, weight, liftoff_current(gap, weight, 0.02, 0.05, 4.0, 900.0), C=0.02)
    assert (fit.c0, fit.c1, fit.c2) == pytest.approx((0.05, 4.0, 900.0), rel=1e-9)


def test_bad_data_are_rejected_by_name():
    g = np.linspace(1e-3, 4e-3, 5)
    w = np.full(5, 0.07)
    with pytest.raises(MaglevError, match="weight must have shape"):
        fit_liftoff(g, w[:3], w)
    with pytest.raises(MaglevError, match="weight must hold values > 0"):
        fit_liftoff(g, -w, w)
    with pytest.raises(MaglevError, match="gap must hold at least 3 distinct"):
        fit_liftoff(np.full(5, 1e-3), w, w)
    with pytest.raises(MaglevError, match="C must be a finite number > 0"):
        fit_liftoff(g, w, w, C=0.0)
