"""The fixed part of ``maglev_controller.h``: the state struct and the two functions that
every export declares, whatever it computes in (:mod:`maglevkit.export.c`,
:mod:`maglevkit.export.fixed_c`)."""

from __future__ import annotations


def declarations(members: str) -> list[str]:
    """The header's lines for ``mc_state`` (its ``members``, one C line each) and the
    declarations of ``mc_reset`` and ``mc_update``."""
    return [
        "/* The controller's state: plain values only. */",
        "typedef struct {",
        members,
        "} mc_state;",
        "",
        "/* Start afresh, at rest at the first reading y0 (m): as Controller.reset(1, y0). */",
        "void mc_reset(mc_state *s, mc_real y0);",
        "",
        "/* One sample: reading y (m) and command r (m) -> the limited current command, A. */",
        "mc_real mc_update(mc_state *s, mc_real y, mc_real r);",
        "",
    ]
