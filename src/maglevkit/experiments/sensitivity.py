"""Which modelling assumptions make each claim hold: the experiments under rig variants.

Claim 1 (PD holds at about 1.2 mm and fails above about 1.4 mm) depends on effects the
paper does not model (``paper/NOTES.md``, "A warning about claim 1"): the Hall sensor's
non-linearity and range, noise, quantization, actuator saturation and delay. This module
reruns the operating-range sweep of :func:`maglevkit.experiments.paper.sweep` for each
controller, PD's step responses and the Fig. 12-13 runs on a ladder of rigs, from ideal
instruments to the paper's rig and beyond, and judges the six closed-loop claims on each.

Each variant is a set of changes to the base rig by dotted parameter path
(:meth:`maglevkit.plant.Rig.with_`), as values or as factors of the base rig's values. On
the instrument rungs the controllers are redesigned for the changed rig by
:func:`~maglevkit.control.design.default_controllers` (the gains follow from the force law,
the mass and the sampling time, the command limits from the amplifier). On the model-error
rungs (``design_on_base``) the changed rig is the true plant and the controllers are
designed and set up on the nominal rig: the gains, i0, the volts per ampere and the sensor
calibration all come from it (``Plan.design_rig``, ``simulate``'s ``nominal``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from maglevkit.errors import MaglevError
from maglevkit.experiments import claims
from maglevkit.experiments.paper import (
    ALL_CONTROLLERS,
    TDC_READINGS,
    Plan,
    Sweep,
    events,
    simulated_claims,
    step_responses,
    sweep,
)
from maglevkit.plant.rig import IDEAL_ACTUATOR, IDEAL_SENSOR

#: The rig's own sensor, without noise or A/D quantization.
_QUIET_HALL = {k: v for k, v in IDEAL_SENSOR.items() if k != "sensor.kind"}


@dataclass(frozen=True)
class Variant:
    """One rung of the ladder.

    Attributes
    ----------
    name : str
        Short id, e.g. ``"hall"``.
    description : str
        The assumptions, in words.
    changes : dict of str to value
        Dotted parameter paths of the rig and their values.
    design_on_base : bool
        Design and set up the controllers on the nominal rig, not on the changed one:
        the changes are then a model error the controllers do not know of.
    scales : dict of str to float
        Dotted parameter paths and the factors their base-rig values are multiplied by
        (e.g. ``{"mass": 1.3}``), applied after ``changes``.
    """

    name: str
    description: str
    changes: dict[str, Any]
    design_on_base: bool = False
    scales: dict[str, float] = field(default_factory=dict)


#: The ladder, from ideal instruments to the base rig with a computation delay. Every
#: rung changes the base rig, so a user's rig file (``--rig``) gets the same ladder.
VARIANTS: tuple[Variant, ...] = (
    Variant(
        "ideal",
        "ideal sensor (y = z), no noise, no quantization, ideal current source without limits",
        {**IDEAL_SENSOR, **IDEAL_ACTUATOR},
    ),
    Variant(
        "hall",
        "Hall sensor (non-linear, calibrated over 1-2 mm, saturating), no noise, "
        "no quantization; ideal current source",
        {**_QUIET_HALL, **IDEAL_ACTUATOR},
    ),
    Variant(
        "hall-cubic",
        "Hall sensor calibrated by a cubic over 0.5-4 mm instead of a line over 1-2 mm, "
        "no noise, no quantization; ideal current source",
        {
            **_QUIET_HALL,
            **IDEAL_ACTUATOR,
            "sensor.calibration.z_min": 0.5e-3,
            "sensor.calibration.z_max": 4.0e-3,
            "sensor.calibration.degree": 3,
        },
    ),
    Variant(
        "hall+quant",
        "Hall sensor with 12-bit A/D and D/A, no noise; ideal current source",
        {"sensor.noise_std": 0.0, **IDEAL_ACTUATOR, "dac.quantize": True},
    ),
    Variant(
        "hall+noise",
        "Hall sensor with noise, no quantization; ideal current source",
        {"adc.quantize": False, **IDEAL_ACTUATOR},
    ),
    Variant(
        "hall+noise+quant",
        "Hall sensor with noise and 12-bit A/D and D/A; ideal current source",
        {**IDEAL_ACTUATOR, "dac.quantize": True},
    ),
    Variant(
        "ideal-sensor+amp",
        "ideal sensor, no noise or A/D quantization; the paper rig's voltage amplifier "
        "(coil L/R, output limits) and 12-bit D/A",
        dict(IDEAL_SENSOR),
    ),
    Variant("base", "the rig the report runs on (the paper's rig by default), everything on", {}),
    Variant(
        "base+delay",
        "the base rig plus one sample of computation delay",
        {"delay_samples": 1},
    ),
    Variant(
        "eq2-plant",
        "a model error: the magnet's force follows the theoretical law of eq. (2) (about 30 % "
        "weaker than eq. 3 at 3-4 mm gaps), while the controllers are designed from eq. (3) "
        "on the base rig",
        {"force.law": "theoretical"},
        design_on_base=True,
    ),
    Variant(
        "mass+30%",
        "a model error: the magnet is 30 % heavier than the controllers were designed for",
        {},
        design_on_base=True,
        scales={"mass": 1.3},
    ),
    Variant(
        "mass-30%",
        "a model error: the magnet is 30 % lighter than the controllers were designed for",
        {},
        design_on_base=True,
        scales={"mass": 0.7},
    ),
    Variant(
        "R+30%",
        "a model error: the coil's resistance is 30 % above the nominal (a hot winding), so "
        "the amplifier volts the controllers command drive 1/1.3 of the current they intend",
        {},
        design_on_base=True,
        scales={"coil.resistance": 1.3},
    ),
)


@dataclass(frozen=True)
class Row:
    """The sweeps of one variant.

    Attributes
    ----------
    variant : Variant
    sweeps : dict of str to Sweep
        Per controller.
    claims : dict of str to Claim
        The closed-loop claims (all but ``force-theory-vs-exp``, the TDC claims once per
        reading) judged on this variant by
        :func:`~maglevkit.experiments.paper.simulated_claims`, by their ``key``.
    """

    variant: Variant
    sweeps: dict[str, Sweep]
    claims: dict[str, claims.Claim]


def variants(names: tuple[str, ...] | None = None) -> tuple[Variant, ...]:
    """The rungs called ``names`` (in ladder order), or all of :data:`VARIANTS` for ``None``."""
    if names is None:
        return VARIANTS
    known = {v.name for v in VARIANTS}
    for n in names:
        if n not in known:
            raise MaglevError(f"variant must be one of {', '.join(sorted(known))}; got {n!r}")
    return tuple(v for v in VARIANTS if v.name in names)


def variant_rig(rig, variant: Variant):
    """``rig`` with the variant's changes applied, then its scales (factors of ``rig``'s values)."""
    changed = rig.with_(**variant.changes) if variant.changes else rig
    if not variant.scales:
        return changed
    values = rig.to_dict()
    scaled = {}
    for path, factor in variant.scales.items():
        value = values
        for part in path.split("."):
            value = value[part]
        scaled[path] = value * factor
    return changed.with_(**scaled)


def study(rig, plan: Plan, variants: tuple[Variant, ...] = VARIANTS, progress=None,
          base=None) -> list[Row]:
    """Sweep every controller on every variant of ``rig``, and judge the closed-loop claims.

    Per variant: the sweep of every controller, PD's step responses (for
    ``pd-settling``) and the paper's disturbance (the spike) and both loads for the modified
    PD and both readings' TDCs, then :func:`~maglevkit.experiments.paper.simulated_claims`.

    Parameters
    ----------
    rig : Rig
        The base rig (the paper's, or a user's): the plant every rung changes.
    plan : Plan
        Its sweep set-points, run length and hold rule are used. With a ``design_rig``
        (a nominal rig other than ``rig``), the instrument rungs change both rigs alike and
        the model-error rungs design on ``design_rig`` itself.
    variants : tuple of Variant
    progress : Progress, optional
        Stepped once per variant.
    base : (steps, sweeps, disturbances, loads), optional
        Runs already made on ``rig`` under ``plan`` (those of
        :func:`~maglevkit.experiments.reproduction.reproduce`): a rung that changes neither
        (``base``) takes its runs from them instead of running them again.

    Returns
    -------
    list of Row
        One per variant, in order.
    """
    nominal = rig if plan.design_rig is None else plan.design_rig
    rows = []
    for v in variants:
        r = variant_rig(rig, v)
        if v.design_on_base:
            p = replace(plan, design_rig=nominal)
        elif plan.design_rig is not None:
            p = replace(plan, design_rig=variant_rig(plan.design_rig, v))
        else:
            p = plan
        names = ("mpd", *TDC_READINGS)
        if base is not None and r is rig and p is plan:
            b_steps, b_sweeps, b_disturbances, b_loads = base
            sweeps = {name: b_sweeps[name] for name in ALL_CONTROLLERS}
            steps = {"pd": b_steps["pd"]}
            disturbances = {(n, "spike"): b_disturbances[n, "spike"] for n in names}
            loads = {(n, k): b_loads[n, k] for n in names for k in ("start", "step")}
        else:
            sweeps = {name: sweep(r, name, p) for name in ALL_CONTROLLERS}
            steps = {"pd": step_responses(r, "pd", p)}
            disturbances, loads = events(r, names, p, kinds=("spike",))
        judged = simulated_claims(steps, sweeps, disturbances, loads, p)
        rows.append(Row(v, sweeps, {c.key: c for c in judged}))
        if progress is not None:
            progress.step(f"sensitivity: {v.name}")
    return rows


def assumptions(rows: list[Row], key: str) -> str:
    """Under which rungs a claim (by :attr:`~maglevkit.experiments.claims.Claim.key`) gets
    each verdict: one sentence."""
    by: dict[str, list[str]] = {}
    for row in rows:
        by.setdefault(row.claims[key].verdict, []).append(row.variant.name)
    return "; ".join(f"{v} with {', '.join(by[v])}" for v in claims.VERDICTS if v in by)
