"""Discrete-time controllers: PD, model-following PD, Time Delay Control, and the laws the
paper's introduction names: PID, gain scheduling, feedback linearization, sliding mode, LQG.

Each controller does one update per sample on a batch of n independent runs, through a
compiled kernel the simulator can call (:mod:`maglevkit.control.base`). Each control law
is declared once (:mod:`maglevkit.control.law`); :data:`maglevkit.control.laws.LAWS` holds
every law's controller class by the law's name (LQG among them: it is imported from
:mod:`maglevkit.control.lqg`, as it loads python-control). :mod:`maglevkit.control.design`
computes every default gain from stated specifications (:mod:`maglevkit.control.specs`).
"""

from maglevkit.control.base import Controller
from maglevkit.control.feedback_linearization import FeedbackLinearization
from maglevkit.control.gain_scheduled import GainScheduled
from maglevkit.control.law import Law, Param
from maglevkit.control.pd import PD, ModelFollowingPD
from maglevkit.control.pid import PID
from maglevkit.control.sliding_mode import SlidingMode
from maglevkit.control.tdc import TDC

__all__ = [
    "PD", "PID", "TDC", "Controller", "FeedbackLinearization", "GainScheduled", "Law",
    "ModelFollowingPD", "Param", "SlidingMode",
]
