"""A designed controller as a file: its law, its parameters, its specifications, its rig.

``maglev design --controller NAME --out FILE.toml`` writes one (:func:`write_controller`);
``--controller-file FILE.toml`` on ``simulate``, ``run``, ``reproduce`` and ``export``
loads it (:func:`load_controller`). The file is TOML, SI units, four tables::

    [controller]     law = "tdc" (a key of maglevkit.control.laws.LAWS), sample_time (s)
    [params]         every parameter of the law by name (docs/control.md), each with its
                     unit and where the design took it from in a comment
    [specs]          every design specification (maglevkit.control.design.Specs)
    [rig]            the rig it was designed on, as ``maglev rig`` writes it; its
                     design_z0 is the operating point

Reading is as strict as a rig file's: every key is required, an unknown key or a value of
the wrong type is one :class:`~maglevkit.errors.MaglevError` line naming the file and the
key. The parameters are checked by the law's declaration, so an edited gain takes effect
exactly as typed, or is refused with the law's own message.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import tomli_w

from maglevkit import atomic
from maglevkit.control.base import Controller
from maglevkit.control.design import Specs
from maglevkit.control.laws import LAWS
from maglevkit.errors import MaglevError
from maglevkit.plant import Rig
from maglevkit.tomlfile import read_toml

HEADER = """\
# maglevkit controller: one designed controller, its specifications and its rig.
# All values are SI: m, s, kg, A, V. Edit a value and load the file with
# --controller-file on maglev simulate, run, reproduce or export. Every key is required;
# `maglev design --controller NAME --out FILE` writes one.
"""

#: The tables of a controller file, in order.
TABLES = ("controller", "params", "specs", "rig")


@dataclass(frozen=True)
class ControllerFile:
    """A controller file, read and checked.

    Attributes
    ----------
    controller : Controller
        The controller, built from ``[controller]`` and ``[params]``.
    specs : Specs
        The specifications it was designed from.
    rig : Rig
        The rig it was designed on (its nominal rig: the calibration and the volts per
        ampere of its software come from it).
    path : Path
        Where it was read from.
    """

    controller: Controller
    specs: Specs
    rig: Rig
    path: Path


def _line(key: str, value: Any, comment: str) -> str:
    if isinstance(value, tuple):  # a pair of poles, on one line
        text = f"{key} = [{', '.join(tomli_w.dumps({'v': float(v)})[4:].strip() for v in value)}]"
    else:
        text = tomli_w.dumps({key: value}).rstrip("\n")
    return f"{text}  # {comment}\n" if comment else f"{text}\n"


def controller_toml(
    controller: Controller, rig: Rig, specs: Specs, sources: dict[str, str] | None = None
) -> str:
    """The controller file's text (module docstring).

    Parameters
    ----------
    controller : Controller
        One parameter set of a law in :data:`maglevkit.control.laws.LAWS`.
    rig : Rig
        The rig it was designed on.
    specs : Specs
        The specifications it was designed from.
    sources : dict of str to str, optional
        Where each parameter came from (:attr:`~maglevkit.control.design.LoopReport.sources`),
        for the comments.

    Raises
    ------
    MaglevError
        For a batch of parameter sets, or a controller without a declared law.
    """
    law = type(controller).law
    if law is None or LAWS.get(law.name) is not type(controller):
        raise MaglevError(
            f"only a controller of {', '.join(LAWS)} can be written to a file; "
            f"got {controller.name!r}"
        )
    values = controller.parameters()
    sources = sources or {}
    out = [HEADER, f"\n[controller]  # {law.title}\n"]
    variant = "" if controller.name == law.name else f"; this controller is {controller.name}"
    out.append(_line("law", law.name, f"the control law ({type(controller).__name__}){variant}"))
    out.append(_line("sample_time", controller.sample_time, "s, the sampling period it runs at"))
    out.append("\n[params]  # the law's parameters (docs/control.md)\n")
    for p in law.params:
        note = f"{p.unit + ', ' if p.unit else ''}{p.doc}"
        if p.name in sources:
            note += f"; from {sources[p.name]}"
        out.append(_line(p.name, values[p.name], note))
    out.append("\n[specs]  # the design specifications (maglevkit.control.design.Specs)\n")
    for f in fields(Specs):
        value = getattr(specs, f.name)
        out.append(_line(f.name, value, f.metadata["unit"]))
    out.append("\n[rig]  # the rig it was designed on; design_z0 is the operating point\n")
    out.append(rig.toml_body("rig."))
    return "".join(out)


def write_controller(
    path: str | os.PathLike,
    controller: Controller,
    rig: Rig,
    specs: Specs,
    sources: dict[str, str] | None = None,
) -> Path:
    """Write :func:`controller_toml` to ``path``, whole or not at all; return the path."""
    return atomic.write_text(path, controller_toml(controller, rig, specs, sources))


def _table(data: dict, name: str, keys: tuple[str, ...] | None = None) -> dict:
    value = data.get(name)
    if not isinstance(value, dict):
        raise MaglevError(f"[{name}] is missing or not a table")
    if keys is not None:
        for key in value:
            if key not in keys:
                raise MaglevError(
                    f"{name}.{key} is not a key of [{name}]; allowed: {', '.join(keys)}"
                )
        for key in keys:
            if key not in value:
                raise MaglevError(f"{name}.{key} is missing")
    return value


def _typed(name: str, value: Any, choice: bool) -> Any:
    """A value read from the file must have its type: a string for a choice, else a number."""
    if choice:
        ok = isinstance(value, str)
    else:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not ok:
        raise MaglevError(f"{name} must be {'a string' if choice else 'a number'}; got {value!r}")
    return value


def parse_controller(data: dict) -> tuple[Controller, Specs, Rig]:
    """The controller, specifications and rig of a controller file's tables.

    Raises
    ------
    MaglevError
        For an unknown or missing table or key, a value of the wrong type, a value the
        law, the specifications or the rig refuse, or a sample time that is not the rig's.
    """
    for key in data:
        if key not in TABLES:
            raise MaglevError(
                f"{key} is not a table of a controller file; allowed: {', '.join(TABLES)}"
            )
    head = _table(data, "controller", ("law", "sample_time"))
    law_name = head["law"]
    if law_name not in LAWS:
        raise MaglevError(f"controller.law must be one of {', '.join(LAWS)}; got {law_name!r}")
    cls = LAWS[law_name]
    ts = _typed("controller.sample_time", head["sample_time"], choice=False)
    names = tuple(p.name for p in cls.law.params)
    params = _table(data, "params", names)
    typed = {p.name: _typed(f"params.{p.name}", params[p.name], p.is_choice)
             for p in cls.law.params}
    try:
        controller = cls(ts, **typed)
    except MaglevError as exc:
        named = str(exc).split()[0].split("[")[0] in names
        raise MaglevError(f"params.{exc}" if named else str(exc)) from None
    specs = Specs.from_dict(_table(data, "specs"), "specs.")
    try:
        rig = Rig.from_dict(_table(data, "rig"))
    except MaglevError as exc:
        raise MaglevError(f"rig.{exc}") from None
    if controller.sample_time != rig.sample_time:
        raise MaglevError(
            f"controller.sample_time must equal the rig's sample_time = {rig.sample_time:g} s; "
            f"got {controller.sample_time:g} s"
        )
    return controller, specs, rig


def load_controller(path: str | os.PathLike) -> ControllerFile:
    """Read and check a controller file (module docstring).

    Raises
    ------
    MaglevError
        One line naming the file: unreadable or not TOML (as for a rig file), or any
        error of :func:`parse_controller`.
    """
    data = read_toml(
        path, "controller file", "`maglev design --controller NAME --out FILE` writes one"
    )
    try:
        controller, specs, rig = parse_controller(data)
    except MaglevError as exc:
        raise MaglevError(f"{path}: {exc}") from None
    return ControllerFile(controller, specs, rig, Path(path))
