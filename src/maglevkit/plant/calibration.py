"""The paper's calibration experiment (sec. 2): fit eq. (3) from lift-off data.

An object of weight W is attached to the magnet, which rests at gap ``g`` below the
solenoid; the current is raised until the magnet lifts off. At that least lifting
current ``i`` the levitation force equals the weight, so eq. (3) gives

``i = (W / C) (c0 + c1 g + c2 g^2)``,

which is linear in (c0, c1, c2) for a given C. Only the ratios of C, c0, c1, c2 are
determined by the data (scaling all four leaves the law unchanged), so C is fixed (the
paper's 0.01786 N/A by default) and the three denominator coefficients are fitted by
linear least squares on the measured currents.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from maglevkit import validate
from maglevkit.errors import MaglevError


@dataclass(frozen=True)
class LiftoffFit:
    """Eq. (3)'s coefficients fitted to lift-off data.

    Attributes
    ----------
    C : float
        The fixed numerator, N/A.
    c0, c1, c2 : float
        Denominator coefficients: 1, 1/m, 1/m^2.
    residual_rms : float
        Root-mean-square current residual, A.
    stderr : ndarray, shape (3,)
        Standard errors of (c0, c1, c2) from the residual variance.
    """

    C: float
    c0: float
    c1: float
    c2: float
    residual_rms: float
    stderr: np.ndarray

    def coefficients(self) -> dict[str, float]:
        """``{"C", "c0", "c1", "c2"}``, ready for ``rig.with_`` under ``force.``."""
        return {"C": self.C, "c0": self.c0, "c1": self.c1, "c2": self.c2}


def liftoff_current(gap: Any, weight: Any, C: float, c0: float, c1: float,
                    c2: float) -> np.ndarray:
    """Least lifting current, A, by eq. (3), for gaps (m) and weights (N) (broadcast)."""
    g = np.asarray(gap, dtype=float)
    return np.asarray(weight, dtype=float) / C * (c0 + c1 * g + c2 * g * g)


def fit_liftoff(gap: Any, weight: Any, current: Any, C: float = 0.01786) -> LiftoffFit:
    """Fit eq. (3)'s denominator by least squares on the lift-off currents.

    Parameters
    ----------
    gap : array_like, shape (N,)
        Gap at rest for each trial, m (>= 0).
    weight : array_like, shape (N,)
        Weight of magnet plus attached object, N (> 0).
    current : array_like, shape (N,)
        Least lifting current, A.
    C : float
        The numerator held fixed, N/A.

    Returns
    -------
    LiftoffFit
    """
    g = validate.finite_array("gap", gap, (None,))
    w = validate.finite_array("weight", weight, g.shape)
    i = validate.finite_array("current", current, g.shape)
    C = validate.positive("C", C)
    if g.size < 4:
        raise MaglevError(f"gap must hold at least 4 trials to fit 3 coefficients; got {g.size}")
    if np.any(g < 0):
        raise MaglevError(f"gap must hold values >= 0 m; got min {g.min()!r}")
    if np.any(w <= 0):
        raise MaglevError(f"weight must hold values > 0 N; got min {w.min()!r}")
    if np.unique(g).size < 3:
        raise MaglevError("gap must hold at least 3 distinct gaps to fit a quadratic")
    a = (w / C)[:, None] * np.vander(g, 3, increasing=True)
    coef, _, _, _ = np.linalg.lstsq(a, i, rcond=None)
    resid = i - a @ coef
    dof = g.size - 3
    cov = np.linalg.inv(a.T @ a) * (resid @ resid) / dof
    return LiftoffFit(C=C, c0=float(coef[0]), c1=float(coef[1]), c2=float(coef[2]),
                      residual_rms=float(np.sqrt(np.mean(resid**2))),
                      stderr=np.sqrt(np.diag(cov)))
