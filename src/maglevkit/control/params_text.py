"""A controller's law and parameters as one line of text, and back: what a run log keeps.

``maglev run --out`` writes the controller it ran into the log's ``# key: value`` lines
(:mod:`maglevkit.rt.loop`), so that ``maglev replay`` runs the same controller on the
model. The line is ``name=value`` pairs separated by ``"; "``, in the law's parameter
order, each number written with ``repr`` (every bit kept), a choice as its string:

>>> from maglevkit.control import PD
>>> pd = PD(0.001, i0=0.3, kp=40.0, kD=0.5, derivative_bandwidth=300.0, u_max=2.0)
>>> text = params_text(pd)
>>> text
'i0=0.3; kp=40.0; kD=0.5; derivative_bandwidth=300.0; u_max=2.0; u_min=0.0'
>>> controller_from_text("pd", 0.001, text).parameters() == pd.parameters()
True
"""

from __future__ import annotations

from maglevkit.control.base import Controller
from maglevkit.control.laws import LAWS
from maglevkit.errors import MaglevError

#: Between two ``name=value`` pairs.
SEPARATOR = "; "


def params_text(controller: Controller) -> str:
    """The parameters of a single-run ``controller`` of a declared law, as one line.

    Raises
    ------
    MaglevError
        For a controller without a declared law (a C export) or a batch.
    """
    law = type(controller).law
    if law is None:
        raise MaglevError(f"the controller {controller.name!r} has no declared law's parameters")
    values = controller.parameters()
    return SEPARATOR.join(f"{p.name}={values[p.name]!r}".replace("'", "") for p in law.params)


def controller_from_text(law_name: str, sample_time: float, text: str) -> Controller:
    """The controller of law ``law_name`` at ``sample_time`` s with the parameters of
    :func:`params_text`.

    Raises
    ------
    MaglevError
        For an unknown law, a pair without ``=``, an unknown, missing or repeated name, a
        value that is not a number where the law wants one, or a value the law refuses.
    """
    if law_name not in LAWS:
        raise MaglevError(f"controller law must be one of {', '.join(LAWS)}; got {law_name!r}")
    cls = LAWS[law_name]
    declared = {p.name: p for p in cls.law.params}
    values: dict[str, object] = {}
    for pair in filter(None, (part.strip() for part in text.split(SEPARATOR.strip()))):
        name, sep, value = (s.strip() for s in pair.partition("="))
        if not sep or name not in declared or name in values:
            raise MaglevError(
                f"controller parameters: {pair!r} is not a new NAME=VALUE of the {law_name} "
                f"law's {', '.join(declared)}"
            )
        if declared[name].is_choice:
            values[name] = value
            continue
        try:
            values[name] = float(value)
        except ValueError:
            raise MaglevError(
                f"controller parameters: {name} must be a number; got {value!r}"
            ) from None
    missing = [name for name in declared if name not in values and declared[name].required]
    if missing:
        raise MaglevError(f"controller parameters: {', '.join(missing)} missing")
    return cls(sample_time, **values)
