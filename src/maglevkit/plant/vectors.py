"""The packed parameter vectors of the plant's kernels: their layouts and codes.

The compiled kernels (:mod:`maglevkit.plant.kernels`) read the sensor, actuator and plant
vectors by name through these layouts (``sp[SP.kind]``, ``pp[EXP.C]``); the rig packs them
(:meth:`maglevkit.plant.Rig.sensor_params`, ``actuator_params``, ``plant_params``). This
module imports no Numba, so a command that only builds or prints a rig loads none.

Flags and choices are stored as float codes (``0.0`` / ``1.0``, or a small integer).

- The sensor vector ``sp`` is :data:`SENSOR` (kind, A/D, calibration) followed by the
  block of its kind: :data:`IDEAL_SENSOR` or :data:`HALL_SENSOR`.
- The actuator vector ``ap`` is :data:`ACTUATOR`.
- The plant vector ``pp`` is :data:`PLANT` followed by the block of its force law:
  :data:`EXPERIMENTAL_LAW` (eq. 3), :data:`TABLE_LAW` (a spline: ``n`` gaps, ``n`` values
  of phi (N/A) and ``n`` slopes dphi/dgap (N/(A m)) follow it), :data:`LINEAR_LAW`,
  :data:`POWER_LAW` or :data:`GRID_LAW` (its data from :data:`GRID_DATA` on).

A new sensor kind, amplifier feature or force law declares its block here with
:meth:`Layout.then <maglevkit.layout.Layout.then>`, packs it where the rig builds the
vector, and gives the kernel its branch. ``docs/plant.md`` prints every table
(:func:`layout_tables`).
"""

from __future__ import annotations

from maglevkit.layout import Layout

# -- the sensor vector ------------------------------------------------------------------
SENSOR = Layout(
    "sensor",
    [
        ("kind", "", "0 = ideal linear transducer, 1 = Hall sensor, 2 = a measured curve"),
        ("adc_on", "", "1 = quantize and clip to the A/D span, 0 = ideal A/D"),
        ("adc_lo", "V", "A/D span, low end"),
        ("adc_hi", "V", "A/D span, high end"),
        ("adc_levels", "", "A/D codes, 2**bits"),
        ("cal0", "m", "calibration z = cal0 + cal1 v + cal2 v^2 + cal3 v^3: constant"),
        ("cal1", "m/V", "calibration: coefficient of v"),
        ("cal2", "m/V^2", "calibration: coefficient of v^2"),
        ("cal3", "m/V^3", "calibration: coefficient of v^3"),
        ("comp", "V/A", "feedthrough compensation: the calibration reads v - comp u, u the "
         "last current command"),
    ],
)
SP = SENSOR.index

#: Sensor kind 0: ``v = gain * z``.
IDEAL_SENSOR = SENSOR.then("ideal_sensor", [("gain", "V/m", "output per metre")])
IDEAL = IDEAL_SENSOR.index

#: Sensor kind 1: a Hall sensor on the axis below the magnet.
HALL_SENSOR = SENSOR.then(
    "hall_sensor",
    [
        ("bscale", "T", "mu0 M / 2 of the magnet (M = moment / volume)"),
        ("radius", "m", "magnet radius"),
        ("height", "m", "magnet height"),
        ("distance", "m", "sensor below the magnet's bottom face at z = 0"),
        ("feedthrough", "T/A", "coil field at the sensor per ampere"),
        ("null", "V", "output at zero field"),
        ("sensitivity", "V/T", "output per tesla"),
        ("v_low", "V", "lowest output (saturation)"),
        ("v_high", "V", "highest output (saturation)"),
    ],
)
HALL = HALL_SENSOR.index

#: Sensor kind 2: ``v = curve(z) + feedthrough * i``, clipped; the curve's data follow.
CURVE_SENSOR = SENSOR.then(
    "curve_sensor",
    [
        ("feedthrough", "V/A", "the coil's share of the output per ampere"),
        ("v_low", "V", "lowest output (saturation)"),
        ("v_high", "V", "highest output (saturation)"),
        ("form", "", "0 = polynomial (n coefficients a0.. follow), 1 = spline (n knots, n "
         "values, n slopes follow)"),
        ("n", "", "coefficients, or knots"),
        ("uniform", "", "spline form: 1 = equally spaced knots"),
    ],
)
CURVE = CURVE_SENSOR.index
#: Where the curve's data start (its coefficients, or its spline's knots).
CURVE_DATA = CURVE_SENSOR.stop

SENSOR_IDEAL = 0
SENSOR_HALL = 1
SENSOR_CURVE = 2

# -- the actuator vector ----------------------------------------------------------------
ACTUATOR = Layout(
    "actuator",
    [
        ("mode", "", "0 = voltage amplifier (q in V), 1 = current source (q in A), "
         "2 = PWM stage (q in V; its duty steps are the converter below)"),
        ("volts_per_amp", "V/A", "D/A volts per ampere of command: R / voltage gain, or "
         "1 / current gain"),
        ("dac_on", "", "1 = quantize and clip to the D/A span, 0 = ideal D/A"),
        ("dac_lo", "V", "D/A span, low end"),
        ("dac_hi", "V", "D/A span, high end"),
        ("dac_levels", "", "D/A codes, 2**bits"),
        ("gain", "", "amplifier gain: V/V (voltage mode) or A/V (current mode)"),
        ("saturate", "", "1 = clip the output to [out_min, out_max], 0 = no limits"),
        ("out_min", "", "lowest output: V (voltage mode) or A (current mode)"),
        ("out_max", "", "highest output: V (voltage mode) or A (current mode)"),
    ],
)
AP = ACTUATOR.index

MODE_VOLTAGE = 0
MODE_CURRENT = 1
MODE_PWM = 2

# -- the plant vector -------------------------------------------------------------------
PLANT = Layout(
    "plant",
    [
        ("mass", "kg", "levitated mass"),
        ("g", "m/s^2", "gravitational acceleration"),
        ("R", "ohm", "coil resistance"),
        ("L", "H", "coil inductance far from the magnet (L(gap) = L + L_gap a / (a + gap))"),
        ("L_gap", "H", "the inductance the magnet adds at gap 0"),
        ("L_length", "m", "a: the gap over which the added inductance halves"),
        ("back_emf", "", "motional EMF = back_emf * dF/di * dz/dt, V (0: none)"),
        ("current_tau", "s", "current source's time constant (0: the current follows at once)"),
        ("mode", "", "amplifier mode, as the actuator's"),
        ("law", "", "force law: 0 eq. (3), 1 phi table, 2 linear, 3 power, 4 F(gap, i) grid"),
        ("h", "m", "gap at z = 0"),
    ],
)
PP = PLANT.index

#: The plant's state, as a row of a start-state table (the replay's ``x0`` (S, 3)).
PLANT_STATE = Layout(
    "plant_state",
    [
        ("z", "m", "magnet position above rest"),
        ("v", "m/s", "magnet velocity"),
        ("i", "A", "coil current"),
    ],
)
X = PLANT_STATE.index

#: Law 0, eq. (3): phi(gap) = C / (c0 + c1 gap + c2 gap^2).
EXPERIMENTAL_LAW = PLANT.then(
    "experimental_law",
    [
        ("C", "N/A", "numerator"),
        ("c0", "1", "constant term of the denominator"),
        ("c1", "1/m", "gap term of the denominator"),
        ("c2", "1/m^2", "squared-gap term of the denominator"),
    ],
)
EXP = EXPERIMENTAL_LAW.index

#: Law 1: F = i phi(gap), phi a cubic spline through tabulated gaps (a :data:`SPLINE`).
TABLE_LAW = PLANT.then(
    "table_law",
    [
        ("n", "", "nodes; n gaps (m), n values of phi (N/A), n slopes (N/(A m)) follow"),
        ("uniform", "", "1 = the gaps are equally spaced (found in one step), 0 = bisection"),
    ],
)
TAB = TABLE_LAW.index
#: Where the table's spline data start (its knots).
TABLE_DATA = TABLE_LAW.stop

#: Law 2: F = F0 + K_z (z - z0) + K_i (i - i0).
LINEAR_LAW = PLANT.then(
    "linear_law",
    [
        ("z0", "m", "operating point"),
        ("i0", "A", "operating current"),
        ("F0", "N", "force at the operating point"),
        ("K_z", "N/m", "stiffness dF/dz"),
        ("K_i", "N/A", "force per ampere dF/di"),
    ],
)
LIN = LINEAR_LAW.index

#: Law 3: F = k sgn(w) |w|^n / (gap + d0)^p with w = i + i_c.
POWER_LAW = PLANT.then(
    "power_law",
    [
        ("k", "", "force constant, N m^p / A^n"),
        ("n", "1", "exponent of the current"),
        ("p", "1", "exponent of the gap"),
        ("i_c", "A", "current offset (a permanent magnet's pull on the core, in amperes)"),
        ("d0", "m", "gap offset"),
    ],
)
POW = POWER_LAW.index

#: Law 4: F(gap, i) a bicubic spline on a grid of gaps and currents.
GRID_LAW = PLANT.then(
    "grid_law",
    [
        ("nx", "", "gaps of the grid; nx gaps (m) follow"),
        ("ny", "", "currents of the grid; ny currents (A) follow the gaps"),
    ],
)
GRID = GRID_LAW.index
#: Where the grid law's gaps start; the currents, then F, dF/dgap, dF/di and d2F/dgap di
#: at every node (gap-major, ``nx * ny`` each) follow.
GRID_DATA = GRID_LAW.stop

LAW_EXPERIMENTAL = 0
LAW_TABLE = 1
LAW_LINEAR = 2
LAW_POWER = 3
LAW_GRID = 4

#: Every layout of this module, in the order ``docs/plant.md`` prints them.
LAYOUTS = (SENSOR, IDEAL_SENSOR, HALL_SENSOR, CURVE_SENSOR, ACTUATOR, PLANT, EXPERIMENTAL_LAW,
           TABLE_LAW, LINEAR_LAW, POWER_LAW, GRID_LAW)


def layout_tables() -> str:
    """Every packed-vector layout of this module as Markdown, one table per layout."""
    return "\n\n".join(f"`{lay.name}` (indices {lay.start}-{lay.stop - 1}):\n\n{lay.markdown()}"
                       for lay in LAYOUTS)
