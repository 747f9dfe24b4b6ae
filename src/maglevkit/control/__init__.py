"""Discrete-time controllers: PD, model-following PD and Time Delay Control.

Each controller does one update per sample on a batch of n independent runs, through a
compiled kernel the simulator can call (:mod:`maglevkit.control.base`).
:mod:`maglevkit.control.design` computes every default gain from stated specifications.
"""

from maglevkit.control.base import Controller
from maglevkit.control.pd import PD, ModelFollowingPD
from maglevkit.control.tdc import TDC

__all__ = ["PD", "TDC", "Controller", "ModelFollowingPD"]
