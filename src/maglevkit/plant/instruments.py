"""The rig's instruments: Hall sensor and its calibration, A/D and D/A, amplifier.

The paper names a Honeywell SS49 Hall sensor, 12-bit A/D and D/A, and an HP 6023A
power supply, and leaves their spans, gains and the sensor's placement open
(``NOTES.md``). Every choice below is a parameter; the defaults and why they were
chosen are in ``docs/plant.md``. The chains themselves are the compiled kernels
:func:`maglevkit.plant.kernels.measure` and :func:`~maglevkit.plant.kernels.actuate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from maglevkit.errors import MaglevError
from maglevkit.layout import concat
from maglevkit.plant import vectors
from maglevkit.plant.params import Params, group, param
from maglevkit.plant.tables import load_curve, phi_spline

SENSOR_KINDS = ("ideal", "hall", "curve")
AMPLIFIER_MODES = ("voltage", "current", "pwm")

_HALL = {"kind": ("hall",)}
_CURVE = {"kind": ("curve",)}
_RAILS = {"kind": ("hall", "curve")}
_VOLTAGE = {"mode": ("voltage",)}
_CURRENT = {"mode": ("current",)}
_PWM = {"mode": ("pwm",)}


@dataclass(frozen=True)
class Calibration(Params):
    """Static calibration of the sensor: a least-squares polynomial z(v) over a range.

    The magnet is held at ``points`` equally spaced positions in [z_min, z_max] with the
    coil current at ``current``; the noise-free sensor output is recorded and a
    polynomial of ``degree`` in the voltage is fitted to the positions. The paper gives
    the sensor's usable range as 1-2 mm, hence the default range.

    ``compensation`` (V/A) removes the coil's feedthrough from the reading: the reading is
    the polynomial of ``v - compensation * u``, with ``u`` the current command the software
    last wrote (the calibration itself subtracts ``compensation * current``). Set it to the
    sensor's feedthrough (``curve_feedthrough``, or ``sensitivity * feedthrough`` for the
    Hall sensor) to cancel it; 0 (the default) reads the voltage as it is.
    """

    z_min: float = param(1.0e-3, "m", ("non_negative",), "lowest calibration position")
    z_max: float = param(2.0e-3, "m", ("positive",), "highest calibration position")
    points: int = param(11, "", ("integer", 2, 10_000), "calibration positions")
    degree: int = param(1, "", ("integer", 1, 3), "polynomial degree of z(v), 1 to 3")
    current: float = param(0.0, "A", ("finite",), "coil current during the calibration")
    compensation: float = param(0.0, "V/A", ("finite",),
                                "feedthrough removed from the reading per ampere of command "
                                "(0: none)")

    def _check(self) -> None:
        if self.z_max <= self.z_min:
            raise MaglevError(f"z_max must be > z_min = {self.z_min!r} m; got {self.z_max!r}")
        if self.points <= self.degree:
            raise MaglevError(
                f"points must be > degree = {self.degree}; got {self.points!r}"
            )


@dataclass(frozen=True)
class Sensor(Params):
    """Position sensor: an SS49-class Hall sensor on the axis, a measured curve, or an ideal one.

    ``hall``: the sensor sits on the axis, ``distance`` below the magnet's bottom face
    when the magnet rests at z = 0, so it sees the magnet's axial field at
    ``distance + z`` plus the coil's field ``feedthrough * i``; its output is
    ``null_voltage + sensitivity * B``, clipped to [output_min, output_max].
    ``curve``: any sensor with a curved response (optical, infrared, a Hall sensor with a
    power-law calibration): ``v = curve(z) + curve_feedthrough * i``, clipped to
    [output_min, output_max]. ``curve`` is a polynomial, its coefficients ``[a0, a1, ...]``
    in V, V/m, V/m^2, ... (``v = a0 + a1 z + ...``), or a CSV file of z and v with the coil
    off (:mod:`maglevkit.plant.tables`), interpolated by the not-a-knot cubic spline and
    continued along its end slopes; the feedthrough may have either sign.
    ``ideal``: ``v = ideal_gain * z`` exactly, and the calibration is its exact inverse.
    """

    kind: str = param("hall", "", ("choice", SENSOR_KINDS), "sensor model")
    distance: float = param(2.5e-3, "m", ("non_negative",),
                            "sensor below the magnet's bottom face at z = 0 (assumed)",
                            when=_HALL)
    null_voltage: float = param(2.5, "V", ("finite",), "output at zero field (5 V supply)",
                                when=_HALL)
    sensitivity: float = param(14.0, "V/T", ("positive",),
                               "1.4 mV/G, SS49E typical at 5 V (assumed)", when=_HALL)
    output_min: float = param(0.8, "V", ("finite",), "output saturates below at (assumed)",
                              when=_RAILS)
    output_max: float = param(4.2, "V", ("finite",), "output saturates above at (assumed)",
                              when=_RAILS)
    feedthrough: float = param(2.409e-3, "T/A", ("finite",),
                               "coil field at the sensor per ampere (SquareSolenoid.paper())",
                               when=_HALL)
    noise_std: float = param(1.0e-3, "V", ("non_negative",),
                             "rms noise at the sensor output (assumed)")
    ideal_gain: float = param(1000.0, "V/m", ("positive",),
                              "output per metre of the ideal sensor (1 V/mm)",
                              when={"kind": ("ideal",)})
    curve: Any = param((0.0, 1000.0), "V, V/m, V/m^2, ...", ("curve",),
                       "v(z) with the coil off: polynomial coefficients a0, a1, ..., or a "
                       "CSV file of z and v", when=_CURVE)
    curve_feedthrough: float = param(0.0, "V/A", ("finite",),
                                     "the coil's share of the output per ampere", when=_CURVE)
    calibration: Calibration = group(Calibration, "static calibration to position")

    def _check(self) -> None:
        if self.kind == "curve" and isinstance(self.curve, str):
            try:
                load_curve(self.curve)
            except MaglevError as exc:
                raise MaglevError(f"curve: {exc}") from None
        if self.output_max <= self.output_min:
            raise MaglevError(
                f"output_max must be > output_min = {self.output_min!r} V; "
                f"got {self.output_max!r}"
            )


@dataclass(frozen=True)
class Converter(Params):
    """An A/D or D/A converter: ``bits`` over [v_min, v_max] V; step (v_max - v_min) / 2**bits.

    With ``quantize = false`` the converter is ideal: no rounding and no clipping.
    """

    bits: int = param(12, "", ("integer", 1, 32), "resolution (sec. 4: 12-bit)")
    v_min: float = param(0.0, "V", ("finite",), "span low end (assumed)")
    v_max: float = param(5.0, "V", ("finite",), "span high end (assumed)")
    quantize: bool = param(True, "", ("flag",), "round to codes and clip to the span")

    def _check(self) -> None:
        if self.v_max <= self.v_min:
            raise MaglevError(f"v_max must be > v_min = {self.v_min!r} V; got {self.v_max!r}")

    @property
    def step(self) -> float:
        """One code's width, V."""
        return (self.v_max - self.v_min) / 2**self.bits

    def vector(self) -> list[float]:
        """``[on, lo, hi, levels]`` as packed in the kernels' vectors."""
        return [float(self.quantize), self.v_min, self.v_max, float(2**self.bits)]


@dataclass(frozen=True)
class Amplifier(Params):
    """The coil driver.

    ``voltage``: an HP 6023A-class supply in voltage mode, programmed by the D/A: output
    ``voltage_gain`` times the D/A voltage (0-5 V programs 0-20 V), clipped to
    [voltage_min, voltage_max]; unipolar by default, so it cannot drive a negative current.
    ``current``: a current source programmed by the D/A, output ``current_gain`` times the
    D/A voltage, clipped to [current_min, current_max]; the coil current follows it with
    the first-order time constant ``current_time_constant`` (its closed current loop;
    0: at once). ``pwm``: a switching stage from a ``supply_voltage``, its duty cycle set
    in ``2**duty_bits - 1`` steps (a microcontroller's timer, no D/A), unipolar (0 to the
    supply) or ``bipolar`` (an H-bridge, minus to plus the supply); the coil sees the mean
    voltage (the switching frequency is far above the coil's corner R/L). With
    ``saturate = false`` the voltage and current modes have no output limits.
    """

    mode: str = param("voltage", "", ("choice", AMPLIFIER_MODES),
                      "amplifier type: voltage, current or pwm")
    voltage_gain: float = param(4.0, "V/V", ("positive",), "20 V / 5 V programming (assumed)",
                                when=_VOLTAGE)
    current_gain: float = param(6.0, "A/V", ("positive",), "30 A / 5 V programming (assumed)",
                                when=_CURRENT)
    voltage_min: float = param(0.0, "V", ("finite",), "lowest output voltage", when=_VOLTAGE)
    voltage_max: float = param(20.0, "V", ("finite",), "highest output voltage (HP 6023A)",
                               when=_VOLTAGE)
    current_min: float = param(0.0, "A", ("finite",), "lowest output current", when=_CURRENT)
    current_max: float = param(30.0, "A", ("finite",), "highest output current (HP 6023A)",
                               when=_CURRENT)
    current_time_constant: float = param(0.0, "s", ("non_negative",),
                                         "the current loop's first-order time constant "
                                         "(0: the current follows at once)", when=_CURRENT)
    supply_voltage: float = param(12.0, "V", ("positive",), "the PWM stage's supply",
                                  when=_PWM)
    duty_bits: int = param(8, "", ("integer", 1, 24), "duty-cycle resolution, bits",
                           when=_PWM)
    bipolar: bool = param(False, "", ("flag",),
                          "an H-bridge (minus to plus the supply) rather than 0 to the supply",
                          when=_PWM)
    saturate: bool = param(True, "", ("flag",), "apply the output limits",
                           when={"mode": ("voltage", "current")})

    def _check(self) -> None:
        if self.voltage_max <= self.voltage_min:
            raise MaglevError(
                f"voltage_max must be > voltage_min = {self.voltage_min!r} V; "
                f"got {self.voltage_max!r}"
            )
        if self.current_max <= self.current_min:
            raise MaglevError(
                f"current_max must be > current_min = {self.current_min!r} A; "
                f"got {self.current_max!r}"
            )

    @property
    def sets_current(self) -> bool:
        """Whether the coil current equals the amplifier's output at once (an ideal source)."""
        return self.mode == "current" and self.current_time_constant == 0.0

    @property
    def limits(self) -> tuple[float, float]:
        """The output limits, V (voltage, pwm) or A (current), applied when ``saturate``
        (always by a PWM stage): ``voltage_min, voltage_max``; ``current_min, current_max``;
        ``0`` (or ``-supply`` when bipolar), ``supply``."""
        if self.mode == "pwm":
            return (-self.supply_voltage if self.bipolar else 0.0), self.supply_voltage
        if self.mode == "current":
            return float(self.current_min), float(self.current_max)
        return float(self.voltage_min), float(self.voltage_max)

    def current_range(self, resistance: float) -> tuple[float, float]:
        """The steady coil currents the driver can hold in a coil of ``resistance`` ohm, A:
        the :attr:`limits` of a current source, those of a voltage or PWM stage over R,
        ``(-inf, inf)`` without limits."""
        if self.mode != "pwm" and not self.saturate:
            return -math.inf, math.inf
        lo, hi = self.limits
        return (lo, hi) if self.mode == "current" else (lo / resistance, hi / resistance)


def sensor_vector(sensor: Sensor, magnet: Any, adc: Converter) -> np.ndarray:
    """Pack and calibrate the sensor chain: :data:`~maglevkit.plant.vectors.SENSOR` and the
    block of its kind (:data:`~maglevkit.plant.vectors.IDEAL_SENSOR`, ``HALL_SENSOR`` or
    ``CURVE_SENSOR`` and its data).

    ``magnet`` supplies ``bscale`` (T), ``radius`` and ``height`` (m) (the Hall kind only).
    """
    on, lo, hi, levels = adc.vector()
    head = {"kind": SENSOR_KINDS.index(sensor.kind), "adc_on": on, "adc_lo": lo, "adc_hi": hi,
            "adc_levels": levels, "cal0": 0.0, "cal1": 0.0, "cal2": 0.0, "cal3": 0.0,
            "comp": sensor.calibration.compensation}
    data = np.zeros(0)
    if sensor.kind == "ideal":
        block = (vectors.IDEAL_SENSOR, {"gain": sensor.ideal_gain})
    elif sensor.kind == "hall":
        block = (vectors.HALL_SENSOR, {
            "bscale": magnet.bscale, "radius": magnet.radius, "height": magnet.height,
            "distance": sensor.distance, "feedthrough": sensor.feedthrough,
            "null": sensor.null_voltage, "sensitivity": sensor.sensitivity,
            "v_low": sensor.output_min, "v_high": sensor.output_max,
        })
    else:
        if isinstance(sensor.curve, str):
            spline_head, data = phi_spline(*load_curve(sensor.curve))
            form, n, uniform = 1.0, spline_head["n"], spline_head["uniform"]
        else:
            data = np.asarray(sensor.curve, dtype=float)
            form, n, uniform = 0.0, data.size, 0.0
        block = (vectors.CURVE_SENSOR, {
            "feedthrough": sensor.curve_feedthrough, "v_low": sensor.output_min,
            "v_high": sensor.output_max, "form": form, "n": n, "uniform": uniform,
        })
    sp = np.concatenate([concat((vectors.SENSOR, head), block), data])
    cal = calibration_coefficients(sp, sensor)
    sp[vectors.SP.cal0], sp[vectors.SP.cal1], sp[vectors.SP.cal2], sp[vectors.SP.cal3] = cal
    return sp


def calibration_coefficients(sp: np.ndarray, sensor: Sensor) -> np.ndarray:
    """Coefficients ``[c0, c1, c2, c3]`` of z(v), m, for the sensor packed in ``sp``.

    The ideal sensor gets its exact inverse ``z = v / ideal_gain``; the Hall and curve
    sensors a least-squares polynomial through their noise-free output over the
    calibration range, less ``compensation * current``.

    Raises
    ------
    MaglevError
        If the output does not vary over the calibration range (the sensor saturates).
    """
    coeffs = np.zeros(4)
    if sensor.kind == "ideal":
        coeffs[1] = 1.0 / sensor.ideal_gain
        return coeffs
    cal = sensor.calibration
    z = np.linspace(cal.z_min, cal.z_max, cal.points)
    # lazy: Numba loads on the first kernel call (a rig is built and printed without it)
    from maglevkit.plant import kernels

    v = kernels.sensor_voltage_many(sp, z, np.full_like(z, cal.current))
    v = v - cal.compensation * cal.current
    if np.unique(v).size <= cal.degree:
        raise MaglevError(
            f"sensor.calibration: the sensor output is flat over [{cal.z_min:g}, {cal.z_max:g}]"
            f" m (saturated at {v[0]:g} V); move the range or the sensor"
        )
    coeffs[: cal.degree + 1] = np.polynomial.polynomial.polyfit(v, z, cal.degree)
    return coeffs


def actuator_vector(amplifier: Amplifier, dac: Converter, resistance: float) -> np.ndarray:
    """Pack the actuator chain (:data:`~maglevkit.plant.vectors.ACTUATOR`); ``resistance``
    is the nominal coil's, ohm.

    In voltage mode the command ``u`` A becomes ``u R / voltage_gain`` D/A volts, so the
    steady coil current equals the command; in current mode ``u / current_gain``. A PWM
    stage is the same chain with the duty cycle as its converter: the coil voltage ``u R``
    is rounded to the nearest of the duty steps ``k supply / N``, ``N = 2**duty_bits - 1``,
    ``k`` in 0 .. N (or -N .. N when bipolar), with no D/A and a gain of 1.
    """
    mode = AMPLIFIER_MODES.index(amplifier.mode)
    if amplifier.mode == "pwm":
        steps = 2.0**amplifier.duty_bits - 1.0
        lo, top = amplifier.limits
        levels = (2.0 * steps + 1.0) if amplifier.bipolar else steps + 1.0
        return vectors.ACTUATOR.pack({
            "mode": mode, "volts_per_amp": resistance, "dac_on": 1.0, "dac_lo": lo,
            "dac_hi": lo + levels * top / steps, "dac_levels": levels, "gain": 1.0,
            "saturate": 1.0, "out_min": lo, "out_max": top,
        })
    voltage = amplifier.mode == "voltage"
    gain = amplifier.voltage_gain if voltage else amplifier.current_gain
    lo, hi = amplifier.limits
    on, dac_lo, dac_hi, levels = dac.vector()
    return vectors.ACTUATOR.pack({
        "mode": mode,
        "volts_per_amp": (resistance if voltage else 1.0) / gain,
        "dac_on": on, "dac_lo": dac_lo, "dac_hi": dac_hi, "dac_levels": levels,
        "gain": gain, "saturate": float(amplifier.saturate), "out_min": lo, "out_max": hi,
    })
