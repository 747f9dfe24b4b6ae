"""C99 source from a designed controller: ``maglev_controller.h`` and ``maglev_controller.c``.

The interface is fixed, so firmware and the SIL shim can rely on it::

    typedef double mc_real;        /* float with precision="float" */
    typedef struct { ... } mc_state;
    void    mc_reset(mc_state *s, mc_real y0);               /* as Controller.reset(1, y0) */
    mc_real mc_update(mc_state *s, mc_real y, mc_real r);   /* y, r in m; returns A */

The header also defines ``MC_NAME`` (the controller's name), ``MC_PRECISION``, ``MC_SAMPLE_TIME``
(s) and the command limits ``MC_U_MIN``, ``MC_U_MAX`` (A), which the firmware's safety layer
uses. ``precision="fixed"`` computes in integers instead (:mod:`maglevkit.export.fixed`,
:mod:`maglevkit.export.fixed_c`) and adds ``mc_update_q``, the integer entry point. The
source has no dynamic memory and includes nothing but the header (``<math.h>`` for
``INFINITY`` when a limit is infinite). Every gain is a named ``static const`` with its
unit, its meaning and the specification and rig it came from.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from maglevkit import __version__
from maglevkit.atomic import write_text
from maglevkit.errors import MaglevError
from maglevkit.export.affine import affine_law
from maglevkit.export.fixed import fixed_law
from maglevkit.export.fixed_c import fixed_header, fixed_source
from maglevkit.export.interface import declarations
from maglevkit.export.laws import CLaw, constant_values, law_of, table_values
from maglevkit.validate import one_of

#: The C types of ``mc_real``; ``fixed`` computes in int32 and keeps ``double`` at the edges.
PRECISIONS = {"double": "double", "float": "float", "fixed": "double"}

#: The file names an export writes.
HEADER, SOURCE = "maglev_controller.h", "maglev_controller.c"


@dataclass(frozen=True)
class Export:
    """The text of one exported controller.

    Attributes
    ----------
    name : str
        The controller's name (``pd``, ``tdc-fd``, ...).
    precision : str
        ``"double"``, ``"float"`` or ``"fixed"``.
    header, source : str
        The contents of ``maglev_controller.h`` and ``maglev_controller.c``.
    fields : tuple of str
        The state struct's members, in order.
    """

    name: str
    precision: str
    header: str
    source: str
    fields: tuple[str, ...]

    def write(self, directory: str | os.PathLike) -> tuple[Path, Path]:
        """Write both files into ``directory`` (created if missing), each whole or not at
        all; return their paths."""
        out = Path(directory)
        if out.exists() and not out.is_dir():
            raise MaglevError(f"--out must be a directory; {out} is a file")
        out.mkdir(parents=True, exist_ok=True)
        return write_text(out / HEADER, self.header), write_text(out / SOURCE, self.source)


def literal(x: float, precision: str) -> str:
    """``x`` as a C constant of type ``mc_real`` that reads back as the same double."""
    if math.isinf(x):
        return "INFINITY" if x > 0 else "(-INFINITY)"
    if math.isnan(x):
        raise MaglevError("an exported constant must be finite or infinite; got nan")
    text = repr(float(x))
    if precision == "float":
        return f"{text}f" if _exact_float(x) else f"(mc_real){text}"
    return text


def _exact_float(x: float) -> bool:
    return float(np.float32(x)) == x


def _comment_lines(lines: list[str]) -> str:
    return "\n".join(["/*", *(f" * {line}".rstrip() for line in lines), " */"])


def _provenance(name: str, rig_label: str, specs: Any, sample_time: float) -> list[str]:
    changed = specs.changed() if specs is not None else {}
    spec_text = ", ".join(f"{k} = {v}" for k, v in changed.items()) if changed else "all defaults"
    return [
        f"Controller {name!r}, exported by maglevkit {__version__} (maglev export).",
        f"Rig: {rig_label}; sample time {sample_time:g} s.",
        f"Design specifications (maglevkit.control.design.Specs): {spec_text}.",
        "Units are SI: positions in m, currents in A.",
    ]


def export_c(
    controller: Any,
    *,
    precision: str = "double",
    rig_label: str = "Rig.paper()",
    specs: Any = None,
    rig: Any = None,
) -> Export:
    """The C form of one designed controller.

    Parameters
    ----------
    controller : maglevkit.control.base.Controller
        One parameter set (not a batch) of a law in :data:`maglevkit.export.laws.LAWS`.
    precision : {"double", "float", "fixed"}
        The type of ``mc_real``, or ``fixed``: int32 arithmetic in formats from the rig's
        ranges (one of :data:`maglevkit.export.affine.AFFINE_LAWS`).
    rig_label : str
        How the comments name the rig the controller was designed on (a file path, or
        ``Rig.paper()``).
    specs : maglevkit.control.design.Specs, optional
        The specifications it was designed from; the comments list those that differ from
        the defaults.
    rig : maglevkit.plant.Rig, optional
        Needed for ``fixed``: its stops give the positions' range.

    Returns
    -------
    Export
    """
    precision = one_of("precision", precision, tuple(PRECISIONS))
    law = law_of(controller)
    values = constant_values(controller, law)
    intro = _provenance(controller.name, rig_label, specs, controller.sample_time)
    if precision == "fixed":
        return _export_fixed(controller, law, rig, intro)
    header = _header(controller, law, precision, values, intro)
    source = _source(law, precision, values, table_values(controller, law), intro)
    return Export(controller.name, precision, header, source, tuple(f.name for f in law.fields))


def _export_fixed(controller: Any, law: CLaw, rig: Any, intro: list[str]) -> Export:
    if rig is None:
        raise MaglevError("precision fixed needs the rig: its stops give the positions' range")
    plan = fixed_law(affine_law(controller), (float(rig.stops.z_min), float(rig.stops.z_max)))
    title = f"{law.title}, in fixed point"
    header = fixed_header(plan, controller, _comment_lines([f"{HEADER}: {title}.", *intro]),
                          controller.sample_time)
    source = fixed_source(plan, _comment_lines([f"{SOURCE}: {title}.", *intro]), HEADER)
    return Export(controller.name, "fixed", header, source, plan.law.names)


def _header(controller: Any, law: CLaw, precision: str, values: dict, intro: list[str]) -> str:
    width = max(len(f.name) for f in law.fields)
    members = "\n".join(
        f"    mc_real {f.name};{' ' * (width - len(f.name))} /* {f.unit + ': ' if f.unit else ''}"
        f"{f.doc} */"
        for f in law.fields
    )
    limits = "\n".join(
        f"#define MC_{n} ({literal(values[n], precision)}) /* A: {doc} command limit */"
        for n, doc in (("U_MIN", "lower"), ("U_MAX", "upper"))
    )
    needs_math = any(math.isinf(values[n]) for n in ("U_MIN", "U_MAX"))
    return "\n".join(
        [
            _comment_lines([f"{HEADER}: {law.title}.", *intro]),
            "#ifndef MAGLEV_CONTROLLER_H",
            "#define MAGLEV_CONTROLLER_H",
            "",
            *(["#include <math.h>", ""] if needs_math else []),
            f"typedef {PRECISIONS[precision]} mc_real;",
            "",
            f'#define MC_NAME "{controller.name}"',
            f'#define MC_PRECISION "{precision}"',
            f"#define MC_SAMPLE_TIME {controller.sample_time!r} /* s */",
            limits,
            "",
            *declarations(members),
            "#endif /* MAGLEV_CONTROLLER_H */",
            "",
        ]
    )


def _substitute(body: str) -> str:
    return re.sub(r"\bR\(", "MC_R(", body.replace("$", "MC_"))


def _constant(c: Any, precision: str, values: dict, divisors: tuple[str, ...]) -> str:
    """One ``static const`` with its comment; a divisor of a float export as its reciprocal,
    ``MC_INV_NAME``, with the macro ``MC_OVER_NAME(x)`` (``maglevkit.export.laws``)."""
    unit = f"{c.unit}: " if c.unit else ""
    value = values[c.name]
    text = (
        f"static const mc_real MC_{c.name} = {literal(value, precision)};\n"
        f"    /* {unit}{c.doc}; from {c.source} */"
    )
    if c.name not in divisors:
        return text
    if precision == "double":
        return f"{text}\n#define MC_OVER_{c.name}(x) ((x) / MC_{c.name}) /* as the kernel */"
    return (
        f"static const mc_real MC_INV_{c.name} = {literal(1.0 / value, precision)};\n"
        f"    /* {'1/(' + c.unit + '): ' if c.unit else ''}the reciprocal of the {c.doc}, "
        f"{value!r}, rounded once (a float export multiplies instead of dividing); "
        f"from {c.source} */\n"
        f"#define MC_OVER_{c.name}(x) ((x) * MC_INV_{c.name})"
    )


#: The ``<math.h>`` functions a law's C may call (``$POW`` ...), by precision.
_MATH = ("pow", "fabs", "copysign")


def _math_defines(body: str, precision: str) -> list[str]:
    """``#include <math.h>`` and the ``MC_POW`` ... macros of the functions ``body`` calls
    (none if it calls none)."""
    used = [f for f in _MATH if f"${f.upper()}(" in body]
    if not used:
        return []
    suffix = "f" if precision == "float" else ""
    return [
        "#include <math.h>",
        "",
        *(f"#define MC_{f.upper()} {f}{suffix}" for f in used),
        "",
    ]


def _table(t: Any, precision: str, elements: list[float]) -> str:
    """One ``static const mc_real`` array with its comment."""
    unit = f"{t.unit}: " if t.unit else ""
    rows = [
        ", ".join(literal(x, precision) for x in elements[k : k + 4])
        for k in range(0, len(elements), 4)
    ]
    body = ",\n    ".join(rows)
    return (
        f"static const mc_real MC_{t.name}[{len(elements)}] = {{\n    {body}\n}};\n"
        f"    /* {unit}{t.doc}; from {t.source} */"
    )


def _difference(body: str, precision: str, values: dict) -> tuple[str, list[str]]:
    """``MC_DIFFERENCE(x)``, the filtered difference's new term ``(1 - alpha) x / Ts``
    (``observers.filtered_difference``), if ``body`` uses ``$DIFFERENCE``: the double export
    computes it as the kernel does; the float export multiplies by one constant,
    ``(1 - alpha) / Ts`` computed in double and rounded once (a multiply fewer on a board).
    Returns the text to look for used constants in, and the definition's lines."""
    if "$DIFFERENCE(" not in body:
        return body, []
    if precision == "double":
        return body + " $ALPHA $INV_TS", [
            "/* as the kernel computes it */",
            "#define MC_DIFFERENCE(x) ((MC_R(1.0) - MC_ALPHA) * (x) * MC_INV_TS)",
        ]
    gain = (1.0 - values["ALPHA"]) * values["INV_TS"]
    return body, [
        f"static const mc_real MC_DIFFERENCE_GAIN = {literal(gain, precision)};",
        "    /* 1/s: (1 - ALPHA) * INV_TS, rounded once (a float export multiplies once) */",
        "#define MC_DIFFERENCE(x) ((x) * MC_DIFFERENCE_GAIN)",
    ]


def _source(
    law: CLaw, precision: str, values: dict, tables: dict[str, list[float]], intro: list[str]
) -> str:
    body, difference = _difference(law.helpers + law.reset + law.update, precision, values)
    consts = []
    for c in law.constants:
        used = re.search(rf"\${c.name}\b", body) or c.name in law.divisors
        if c.name in ("U_MIN", "U_MAX") or not used:
            continue  # the limits are in the header; a constant the law never reads is left out
        consts.append(_constant(c, precision, values, law.divisors))
    consts += [_table(t, precision, tables[t.name]) for t in law.tables] + difference
    return "\n".join(
        [
            _comment_lines([f"{SOURCE}: {law.title}.", *intro]),
            f'#include "{HEADER}"',
            "",
            *_math_defines(body, precision),
            "/* A numeric literal of type mc_real. */",
            "#define MC_R(x) ((mc_real)(x))",
            "",
            *consts,
            "",
            "static mc_real mc_limit(mc_real u, mc_real lo, mc_real hi)",
            "{",
            "    const mc_real above = u < lo ? lo : u;",
            "    return above > hi ? hi : above;",
            "}",
            "",
            *([_substitute(law.helpers)] if law.helpers else []),
            "void mc_reset(mc_state *s, mc_real y0)",
            "{",
            _substitute(law.reset),
            "}",
            "",
            "mc_real mc_update(mc_state *s, mc_real y, mc_real r)",
            "{",
            _substitute(law.update),
            "}",
            "",
        ]
    )
