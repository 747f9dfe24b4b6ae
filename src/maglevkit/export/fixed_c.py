"""The C text of a fixed-point export (``maglev export --precision fixed``).

The header keeps the fixed interface (``mc_real`` is ``double``: ``mc_reset`` and
``mc_update`` convert at the edges, for SIL) and adds the integer one a board calls::

    void    mc_reset_q(mc_state *s, int32_t y0_q);
    int32_t mc_update_q(mc_state *s, int32_t y_q, int32_t r_q);  /* counts of 2^-MC_FRAC_Y m
                                                                    in; 2^-MC_FRAC_U A out */

It states every format (``MC_FRAC_*``), each member's and input's range, and each
update's derived error bound. The source holds one named integer constant per coefficient
(with its real value, unit and scale) and the multiply ``mc_mulhi``: inline assembly on an
AVR with a hardware multiplier (10 ``mul`` instructions), and its C reference elsewhere,
which computes the same bits.
"""

from __future__ import annotations

from typing import Any

from maglevkit.export.fixed import FixedLaw, Row

_MULHI = """\
/* mc_mulhi(a, b): floor(sum / 2^32) of the byte products a_i b_j with i + j >= 3 of the
 * unsigned a * b, in (T - 4, T] of T = a b / 2^32. MC_MUL(x, k) is the term k x of a signed
 * x: (x + 2^31) k / 2^32, whose k / 2 each row's bias takes back, with 2 a term that
 * centres the truncation. */
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__) && !defined(MC_MULHI_REFERENCE)
static inline uint32_t mc_mulhi(uint32_t a, uint32_t b)
{
    uint32_t r;
    uint8_t g, z;
    __asm__("clr %[z]\\n\\t"
            "mul %B[a], %D[b]\\n\\t movw %A[r], r0\\n\\t"
            "mul %D[a], %D[b]\\n\\t movw %C[r], r0\\n\\t"
            "mul %C[a], %C[b]\\n\\t add %A[r], r0\\n\\t adc %B[r], r1\\n\\t"
            "adc %C[r], %[z]\\n\\t adc %D[r], %[z]\\n\\t"
            "mul %D[a], %B[b]\\n\\t add %A[r], r0\\n\\t adc %B[r], r1\\n\\t"
            "adc %C[r], %[z]\\n\\t adc %D[r], %[z]\\n\\t"
            "mul %C[a], %D[b]\\n\\t add %B[r], r0\\n\\t adc %C[r], r1\\n\\t adc %D[r], %[z]\\n\\t"
            "mul %D[a], %C[b]\\n\\t add %B[r], r0\\n\\t adc %C[r], r1\\n\\t adc %D[r], %[z]\\n\\t"
            "mul %A[a], %D[b]\\n\\t mov %[g], r0\\n\\t add %A[r], r1\\n\\t"
            "adc %B[r], %[z]\\n\\t adc %C[r], %[z]\\n\\t adc %D[r], %[z]\\n\\t"
            "mul %B[a], %C[b]\\n\\t add %[g], r0\\n\\t adc %A[r], r1\\n\\t"
            "adc %B[r], %[z]\\n\\t adc %C[r], %[z]\\n\\t adc %D[r], %[z]\\n\\t"
            "mul %C[a], %B[b]\\n\\t add %[g], r0\\n\\t adc %A[r], r1\\n\\t"
            "adc %B[r], %[z]\\n\\t adc %C[r], %[z]\\n\\t adc %D[r], %[z]\\n\\t"
            "mul %D[a], %A[b]\\n\\t add %[g], r0\\n\\t adc %A[r], r1\\n\\t"
            "adc %B[r], %[z]\\n\\t adc %C[r], %[z]\\n\\t adc %D[r], %[z]\\n\\t"
            "clr __zero_reg__"
            : [r] "=&r"(r), [g] "=&r"(g), [z] "=&r"(z)
            : [a] "r"(a), [b] "r"(b)
            : "r0");
    return r;
}
#else
static uint32_t mc_mulhi(uint32_t a, uint32_t b)
{
    uint64_t sum = 0;
    for (unsigned i = 0; i < 4u; i++) {
        for (unsigned j = 3u - i; j < 4u; j++) {
            const uint32_t p = ((a >> (8u * i)) & 0xFFu) * ((b >> (8u * j)) & 0xFFu);
            sum += (uint64_t)p << (8u * (i + j));
        }
    }
    return (uint32_t)(sum >> 32);
}
#endif
#define MC_MUL(x, k) mc_mulhi((uint32_t)(x) ^ 0x80000000u, (k))
"""


def _c_name(row: str, source: str = "") -> str:
    return (f"{row}_{source}" if source else row).upper()


def _source_expr(source: str) -> str:
    return source if source in ("y", "r") else f"s->{source}"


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
                f"#define MC_K_{_c_name(name, t.source)} {t.k}u /* "
                f"{_coefficient_unit(units, row.name, t.source)}: {t.source} in {row.name}, "
                f"{t.coefficient!r} = {'+' if t.sign > 0 else '-'}K 2^-{t.exponent} */"
            )
        lines.append(
            f"#define MC_BIAS_{name} ((uint32_t){row.bias}L) /* counts of 2^-{row.frac - row.shift}"
            f" {units[row.name]}: the constant {row.constant!r} {units[row.name]}, less the "
            f"multiplies' offsets */"
        )
    return lines


def _row_expr(row: Row) -> str:
    """The int32 value of ``row`` from the state before the update and the inputs."""
    if row.copy is not None:
        return _source_expr(row.copy)
    name = "U_FREE" if row.name == "u" else _c_name(row.name)
    parts = [f"MC_BIAS_{name}"]
    for t in row.terms:
        sign = "+" if t.sign > 0 else "-"
        parts.append(f"{sign} MC_MUL({_source_expr(t.source)}, MC_K_{_c_name(name, t.source)})")
    total = "(" + "\n                              ".join(parts) + ")"
    if row.shift:
        total = f"({total} << {row.shift})"
    adds = "".join(f" + (uint32_t){_source_expr(a)}" for a in row.adds)
    return f"(int32_t)({total}{adds})"


def _update_q(plan: FixedLaw) -> list[str]:
    lines = [
        "int32_t mc_update_q(mc_state *s, int32_t y, int32_t r)",
        "{",
        "    y = mc_clamp(y, MC_Y_MIN_Q, MC_Y_MAX_Q);",
        "    r = mc_clamp(r, MC_Y_MIN_Q, MC_Y_MAX_Q);",
    ]
    computed = [row for row in plan.rows if row.copy is None]
    for row in computed:
        lines.append(f"    const int32_t {row.name} = {_row_expr(row)};")
    free = _row_expr(plan.command)
    lines.append(f"    const int32_t u = mc_clamp({free}, MC_U_MIN_Q, MC_U_MAX_Q);")
    for row in plan.rows:
        value = "u" if row.copy == "u" else row.name if row.copy is None else row.copy
        lines.append(f"    s->{row.name} = {value};")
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
            "/* The controller's state: plain values only. */",
            "typedef struct {",
            members,
            "} mc_state;",
            "",
            "/* Start afresh at the first reading y0 (m): as Controller.reset(1, y0). */",
            "void mc_reset(mc_state *s, mc_real y0);",
            "",
            "/* One sample: reading y (m) and command r (m) -> the limited current command, A. */",
            "mc_real mc_update(mc_state *s, mc_real y, mc_real r);",
            "",
            "/* The same in integers: y0, y, r in counts of 2^-MC_FRAC_Y m; returns the limited",
            " * command in counts of 2^-MC_FRAC_U A. */",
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
            _MULHI,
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
