"""What the experiments and the commands name: the controllers (section 4's, the TDC
variants, the alternative laws), how the report labels each, and the rig (:func:`load_rig`).

Plain names, without the design machinery (python-control): ``maglev simulate`` checks
``--controller`` and labels its output from here. :mod:`maglevkit.experiments.paper` runs
the experiments on these names.
"""

from __future__ import annotations

import os

from maglevkit.plant import Rig

#: The controllers of section 4, in report order; the claims are judged on these.
CONTROLLERS: tuple[str, ...] = ("pd", "mpd", "tdc")

#: The TDC variants of :func:`maglevkit.control.design.default_controllers`: the paper's
#: (its acceleration estimate is the reference model's acceleration at the observer's
#: state, eq. 20 as printed), and two alternative estimates the control layer offers, the
#: rate of the observer's velocity estimate and a filtered finite difference of y.
TDC_VARIANTS: tuple[str, ...] = ("tdc", "tdc-obs-rate", "tdc-fd")

#: Every controller the experiments run: section 4's, and the alternative TDCs, shown
#: beside the paper's TDC for comparison.
ALL_CONTROLLERS: tuple[str, ...] = (*CONTROLLERS, *TDC_VARIANTS[1:])

#: The laws the paper's introduction names besides its own (:mod:`maglevkit.control
#: .alternatives`), designed on demand (:func:`controller_named`).
ALTERNATIVES: tuple[str, ...] = (
    "pid", "gain-scheduled", "feedback-linearization", "sliding-mode", "lqg",
)

#: Every controller a user can name: the paper's, its TDC variants and the alternatives.
CHOICES: tuple[str, ...] = (*ALL_CONTROLLERS, *ALTERNATIVES)

#: The two readings of eq. (20) the TDC claims are judged under, side by side: the
#: controller that implements each, and its name in the report (``paper/NOTES.md``).
TDC_READINGS: dict[str, str] = {
    "tdc": "literal eq. (20)",
    "tdc-obs-rate": "1 kHz difference of x̂_b",
}

#: The TDC variants judged only in the report's appendix.
APPENDIX_TDCS: tuple[str, ...] = tuple(v for v in TDC_VARIANTS if v not in TDC_READINGS)

#: How the report names them.
LABELS: dict[str, str] = {
    "pd": "PD",
    "mpd": "modified PD",
    "tdc": "TDC (literal eq. 20)",
    "tdc-obs-rate": "TDC (x̂_b difference)",
    "tdc-fd": "TDC (finite difference)",
    "pid": "PID",
    "gain-scheduled": "gain scheduling",
    "feedback-linearization": "feedback linearization",
    "sliding-mode": "sliding mode",
    "lqg": "LQG",
}


def load_rig(path: str | os.PathLike | None = None):
    """The paper's rig, or one read from a TOML file.

    Parameters
    ----------
    path : path-like, optional
        A rig file (``maglev rig`` prints the default one). ``None``: ``Rig.paper()``.

    Returns
    -------
    Rig

    Raises
    ------
    MaglevError
        For an unknown or missing key, or a bad value, in the file.
    FileNotFoundError
        When the file does not exist.
    """
    return Rig.paper() if path is None else Rig.from_toml(path)
