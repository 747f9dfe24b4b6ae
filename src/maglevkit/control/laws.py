"""Every control law's controller class, by the law's name (a controller file's ``law``).

Its own module because it holds :class:`~maglevkit.control.lqg.LQG`, whose gains come from
python-control (``control.dlqr``, ``control.dlqe``) whenever one is built: importing
:mod:`maglevkit.control` alone does not load python-control.
"""

from maglevkit.control.base import Controller
from maglevkit.control.feedback_linearization import FeedbackLinearization
from maglevkit.control.gain_scheduled import GainScheduled
from maglevkit.control.lqg import LQG
from maglevkit.control.pd import PD, ModelFollowingPD
from maglevkit.control.pid import PID
from maglevkit.control.sliding_mode import SlidingMode
from maglevkit.control.tdc import TDC

#: Every control law's controller class, by the law's name (a controller file's ``law``).
LAWS: dict[str, type[Controller]] = {
    cls.law.name: cls
    for cls in (PD, ModelFollowingPD, TDC, PID, GainScheduled, FeedbackLinearization,
                SlidingMode, LQG)
}


def law_tables() -> str:
    """Every law's declaration as Markdown tables (``docs/control.md``)."""
    return "\n\n".join(cls.law.markdown() for cls in LAWS.values())
