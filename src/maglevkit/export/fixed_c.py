"""The C text of a fixed-point export (``maglev export --precision fixed``).

The header keeps the fixed interface (``mc_real`` is ``double``: ``mc_reset`` and
``mc_update`` convert at the edges, for SIL) and adds the integer one a board calls::

    void    mc_reset_q(mc_state *s, int32_t y0_q);
    int32_t mc_update_q(mc_state *s, int32_t y_q, int32_t r_q);  /* counts of 2^-MC_FRAC_Y m
                                                                    in; 2^-MC_FRAC_U A out */

It states every format (``MC_FRAC_*``), each member's and input's range, and each
update's derived error bound. The source holds one named integer constant per coefficient
(with its real value, unit and scale); the header holds the multiply ``mc_mulhi`` (a
board scales its D/A code with it too): inline assembly on an AVR with a hardware
multiplier (10 ``mul`` instructions, 68 cycles in simavr against 168 for a float multiply,
fewer for a coefficient with a zero byte),
and its C reference elsewhere, which computes the same bits.
"""

from __future__ import annotations

from typing import Any

from maglevkit.export.fixed import FixedLaw, Row
from maglevkit.export.interface import declarations

#: The accumulator's bytes A-D are columns 4-7 of the 64-bit sum; column 3 is the guard g.
_COLUMN_ADDS = {
    3: "add %[g], r0\n\tadc %A[acc], r1\n\tadc %B[acc], %[z]\n\tadc %C[acc], %[z]\n\t"
    "adc %D[acc], %[z]",
    4: "add %A[acc], r0\n\tadc %B[acc], r1\n\tadc %C[acc], %[z]\n\tadc %D[acc], %[z]",
    5: "add %B[acc], r0\n\tadc %C[acc], r1\n\tadc %D[acc], %[z]",
    6: "add %C[acc], r0\n\tadc %D[acc], r1",
}


def _mac_asm() -> str:
    """The AVR instructions of ``acc += mulhi(a, k)``: each nonzero byte of ``k`` loaded
    once, the byte products with i + j >= 3 added into the accumulator's columns (10 when
    no byte of ``k`` is zero; a zero byte's products are zero, and the assembler leaves
    them out)."""
    lines = ["clr %[g]", "clr %[z]"]
    for j, byte in zip((3, 2, 1, 0), ("hhi8", "hlo8", "hi8", "lo8"), strict=True):
        lines.append(f".if ((%[k] >> {8 * j}) & 0xff)")
        lines.append(f"ldi %[t], {byte}(%[k])")
        for i in range(3 - j, 4):
            lines.append(f"mul %{'ABCD'[i]}[a], %[t]")
            lines.append(_COLUMN_ADDS[i + j])
        lines.append(".endif")
    lines.append("clr __zero_reg__")
    return "".join(f'"{part}\\n\\t"' for ln in lines for part in ln.split("\n\t"))


_COMPLEMENT = '"com %A[acc]\\n\\t" "com %B[acc]\\n\\t" "com %C[acc]\\n\\t" "com %D[acc]\\n\\t"'

_MULHI = f"""\
/* mc_mulhi(a, b): floor(sum / 2^32) of the byte products a_i b_j with i + j >= 3 of the
 * unsigned a * b, in (T - 4, T] of T = a b / 2^32. MC_MAC_ADD(acc, x, k) adds the term
 * k x of a signed x to the uint32 acc as mc_mulhi(x + 2^31, k), whose k / 2 each row's
 * bias takes back, with 2 a term that centres the truncation; MC_MAC_SUB subtracts it
 * (as ~(~acc + term)). k is a constant. On an AVR with a multiplier they are assembly
 * (10 mul, 67 cycles, fewer for each zero byte of k); elsewhere the C reference, which
 * gives the same bits. */
static inline uint32_t mc_mulhi(uint32_t a, uint32_t b)
{{
    uint64_t sum = 0;
    for (unsigned i = 0; i < 4u; i++) {{
        for (unsigned j = 3u - i; j < 4u; j++) {{
            const uint32_t p = ((a >> (8u * i)) & 0xFFu) * ((b >> (8u * j)) & 0xFFu);
            sum += (uint64_t)p << (8u * (i + j));
        }}
    }}
    return (uint32_t)(sum >> 32);
}}
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__) && !defined(MC_MULHI_REFERENCE)
#define MC_MAC_ASM(mc_acc, mc_x, mc_k, pre, post)                                              \\
    do {{                                                                              \\
        uint8_t mc_g, mc_z, mc_t;                                                     \\
        __asm__(pre {_mac_asm()} post                                                 \\
                : [acc] "+&r"(mc_acc), [g] "=&r"(mc_g), [z] "=&r"(mc_z), [t] "=&d"(mc_t) \\
                : [a] "r"((uint32_t)(mc_x) ^ 0x80000000u), [k] "n"(mc_k)                    \\
                : "r0");                                                              \\
    }} while (0)
#define MC_MAC_ADD(mc_acc, mc_x, mc_k) MC_MAC_ASM(mc_acc, mc_x, mc_k, "", "")
#define MC_MAC_SUB(mc_acc, mc_x, mc_k) MC_MAC_ASM(mc_acc, mc_x, mc_k, {_COMPLEMENT}, {_COMPLEMENT})
#else
#define MC_MAC_ADD(acc, x, k) ((acc) += mc_mulhi((uint32_t)(x) ^ 0x80000000u, (k)))
#define MC_MAC_SUB(acc, x, k) ((acc) -= mc_mulhi((uint32_t)(x) ^ 0x80000000u, (k)))
#endif
"""


def _c_name(row: str, source: str = "") -> str:
    return (f"{row}_{source}" if source else row).upper()


def _source_expr(source: str, saved: frozenset[str] = frozenset()) -> str:
    """How a row reads ``source`` before the update: an input, a member, or a member's old
    value saved before its row stored the new one."""
    if source in ("y", "r"):
        return source
    return f"{source}_old" if source in saved else f"s->{source}"


def _units(plan: FixedLaw) -> dict[str, str]:
    return {"y": "m", "r": "m", "u": "A", **dict(zip(plan.law.names, plan.law.units, strict=True))}


def _coefficient_unit(units: dict[str, str], row: str, source: str) -> str:
    out, into = units[row], units[source]
    return out if not into else f"{out}/({into})" if out else f"1/({into})"


def _constants(plan: FixedLaw) -> list[str]:
    """The integer coefficients and biases, each with its real value, unit and scale."""
    units = _units(plan)
    lines = []
    for row in (*plan.rows, plan.command):
        if row.copy is not None:
            continue
        name = "U_FREE" if row.name == "u" else _c_name(row.name)
        for t in row.terms:
            lines.append(
                f"#define MC_K_{_c_name(name, t.source)} {t.k}UL /* "
                f"{_coefficient_unit(units, row.name, t.source)}: {t.source} in {row.name}, "
                f"{t.coefficient!r} = {'+' if t.sign > 0 else '-'}K 2^-{t.exponent} */"
            )
        lines.append(
            f"#define MC_BIAS_{name} ((uint32_t){row.bias}L) /* counts of 2^-{row.frac - row.shift}"
            f" {units[row.name]}: the constant {row.constant!r} {units[row.name]}, less the "
            f"multiplies' offsets */"
        )
    return lines


def _row_lines(row: Row, target: str, saved: frozenset[str] = frozenset()) -> list[str]:
    """The statements that store ``row``'s int32 value, from the state before the update
    and the inputs, into ``target``."""
    if row.copy is not None:
        return [f"    {target} = {_source_expr(row.copy, saved)};"]
    name = "U_FREE" if row.name == "u" else _c_name(row.name)
    lines = ["    {", f"        uint32_t acc = MC_BIAS_{name};"]
    for t in row.terms:
        op = "ADD" if t.sign > 0 else "SUB"
        k = f"MC_K_{_c_name(name, t.source)}"
        lines.append(f"        MC_MAC_{op}(acc, {_source_expr(t.source, saved)}, {k});")
    total = f"(acc << {row.shift})" if row.shift else "acc"
    adds = "".join(f" + (uint32_t){_source_expr(a, saved)}" for a in row.adds)
    lines += [f"        {target} = (int32_t)({total}{adds});", "    }"]
    return lines


def _reads(row: Row) -> set[str]:
    if row.copy is not None:
        return {row.copy}
    return {t.source for t in row.terms} | set(row.adds)


def _update_q(plan: FixedLaw) -> list[str]:
    """``mc_update_q``: the command first (it reads the whole old state), then each member
    stored as soon as no row left reads its old value, so few values stay live (on an AVR
    they would not fit its registers); a member in a cycle (x_m, v_m) saves its old value."""
    lines = [
        "int32_t mc_update_q(mc_state *s, int32_t y, int32_t r)",
        "{",
        "    int32_t u;",
        *_row_lines(plan.command, "u"),
        "    u = mc_clamp(u, MC_U_MIN_Q, MC_U_MAX_Q);",
    ]
    left = [row for row in plan.rows if row.copy != "u"]
    saved: set[str] = set()
    while left:
        free = [row for row in left if not any(row.name in _reads(o) for o in left if o is not row)]
        row = free[0] if free else left[0]
        if not free:
            lines.append(f"    const int32_t {row.name}_old = s->{row.name};")
            saved.add(row.name)
        lines += _row_lines(row, f"s->{row.name}", frozenset(saved))
        left.remove(row)
    lines += [f"    s->{row.name} = u;" for row in plan.rows if row.copy == "u"]
    lines += ["    return u;", "}"]
    return lines


def _reset_q(plan: FixedLaw) -> list[str]:
    law = plan.law
    lines = [
        "void mc_reset_q(mc_state *s, int32_t y0)",
        "{",
        "    y0 = mc_clamp(y0, MC_Y_MIN_Q, MC_Y_MAX_Q);",
    ]
    for name, gain, offset in zip(law.names, law.reset_gain, law.reset_offset, strict=True):
        if gain == 0.0:
            lines.append(f"    s->{name} = {plan.q(name, offset)}L; /* {offset!r} */")
        elif gain == 1.0 and offset == 0.0 and plan.fracs[name] == plan.fracs["y"]:
            lines.append(f"    s->{name} = y0;")
        else:
            raise ValueError(f"{name}: a reset other than a constant or y0 has no fixed form")
    lines.append("}")
    return lines


def fixed_header(plan: FixedLaw, controller: Any, comment: str, sample_time: float) -> str:
    """The text of ``maglev_controller.h`` for a fixed-point export."""
    units = _units(plan)
    e_u, errors = plan.update_errors()
    width = max(len(n) for n in plan.law.names)
    members = "\n".join(
        f"    int32_t {n};{' ' * (width - len(n))} /* {units[n] or '1'}, counts of 2^-"
        f"{plan.fracs[n]}: |{n}| <= {plan.ranges[n]:.4g}; one update's error <= "
        f"{errors[n]:.3g} */"
        for n in plan.law.names
    )
    u_lo, u_hi = plan.u_limits_q()
    fy, fu = plan.fracs["y"], plan.fracs["u"]
    return "\n".join(
        [
            comment,
            "#ifndef MAGLEV_CONTROLLER_H",
            "#define MAGLEV_CONTROLLER_H",
            "",
            "#include <stdint.h>",
            "",
            _MULHI,
            "typedef double mc_real; /* the SI interface: converted at the edges */",
            "",
            f'#define MC_NAME "{controller.name}"',
            '#define MC_PRECISION "fixed"',
            "#define MC_FIXED 1",
            f"#define MC_SAMPLE_TIME {sample_time!r} /* s */",
            f"#define MC_U_MIN ({plan.law.u_min!r}) /* A: lower command limit */",
            f"#define MC_U_MAX ({plan.law.u_max!r}) /* A: upper command limit */",
            "",
            "/* Formats: an int32 count of 2^-FRAC of the SI unit. Positions (y, r, the",
            f" * position table) are clamped to [{plan.y_lo!r}, {plan.y_hi!r}] m: the rig's",
            " * stops widened by a quarter of the span each side. */",
            f"#define MC_FRAC_Y {fy} /* m: y, r and positions */",
            f"#define MC_FRAC_U {fu} /* A: the command (|free| <= {plan.ranges['u']:.4g} A) */",
            f"#define MC_Y_MIN_Q ({plan.q('y', plan.y_lo)}L) /* {plan.y_lo!r} m */",
            f"#define MC_Y_MAX_Q ({plan.q('y', plan.y_hi)}L) /* {plan.y_hi!r} m */",
            f"#define MC_U_MIN_Q ({u_lo}L) /* MC_U_MIN in counts of 2^-MC_FRAC_U A */",
            f"#define MC_U_MAX_Q ({u_hi}L) /* MC_U_MAX in counts of 2^-MC_FRAC_U A */",
            f"/* One update's command error <= {e_u:.3g} A against the double map of the same",
            " * state (maglevkit.export.fixed: truncation, coefficient and input rounding). */",
            "",
            *declarations(members),
            "/* The same in integers: y0, y, r in counts of 2^-MC_FRAC_Y m, y and r within",
            " * [MC_Y_MIN_Q, MC_Y_MAX_Q] (mc_update and a board's position table clamp them",
            " * there; mc_reset_q clamps y0); returns the limited command in counts of",
            " * 2^-MC_FRAC_U A. */",
            "void mc_reset_q(mc_state *s, int32_t y0);",
            "int32_t mc_update_q(mc_state *s, int32_t y, int32_t r);",
            "",
            "#endif /* MAGLEV_CONTROLLER_H */",
            "",
        ]
    )


def fixed_source(plan: FixedLaw, comment: str, header: str) -> str:
    """The text of ``maglev_controller.c`` for a fixed-point export."""
    fy, fu = plan.fracs["y"], plan.fracs["u"]
    return "\n".join(
        [
            comment,
            f'#include "{header}"',
            "",
            "#include <math.h>",
            "",
            "static int32_t mc_clamp(int32_t x, int32_t lo, int32_t hi)",
            "{",
            "    return x < lo ? lo : (x > hi ? hi : x);",
            "}",
            "",
            "/* The coefficients of the law's state-space (maglevkit.control.design."
            "controller_statespace), folded: */",
            *_constants(plan),
            "",
            *_reset_q(plan),
            "",
            *_update_q(plan),
            "",
            "/* m -> counts of 2^-MC_FRAC_Y m, to nearest, clamped (NaN to the low end). */",
            "static int32_t mc_position_q(mc_real y)",
            "{",
            f"    const mc_real q = floor(y * {2.0**fy!r} + 0.5);",
            "    return q >= (mc_real)MC_Y_MIN_Q",
            "               ? (q <= (mc_real)MC_Y_MAX_Q ? (int32_t)q : MC_Y_MAX_Q)",
            "               : MC_Y_MIN_Q;",
            "}",
            "",
            "void mc_reset(mc_state *s, mc_real y0) { mc_reset_q(s, mc_position_q(y0)); }",
            "",
            "mc_real mc_update(mc_state *s, mc_real y, mc_real r)",
            "{",
            "    const int32_t u = mc_update_q(s, mc_position_q(y), mc_position_q(r));",
            f"    return (mc_real)u * {2.0**-fu!r};",
            "}",
            "",
        ]
    )
