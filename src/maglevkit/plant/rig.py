"""The rig: one tree of frozen, validated parameters, with TOML in and out.

Coordinates (``docs/architecture.md``): ``z`` is the magnet's upward displacement from
its rest on the support, ``z = 0``; the gap to the solenoid is ``h - z``. Every value is
SI. :meth:`Rig.paper` holds the paper's values and the documented defaults for what it
leaves open; :meth:`Rig.ideal` the same rig with ideal instruments, for tests.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from maglevkit import atomic
from maglevkit.errors import MaglevError
from maglevkit.plant import vectors
from maglevkit.plant.force_law import (
    ForceLaw,
    ForceModel,
    experimental_vector,
    file_table_vector,
    linear_vector,
    power_vector,
    table_vector,
)
from maglevkit.plant.instruments import (
    AMPLIFIER_MODES,
    Amplifier,
    Converter,
    Sensor,
    actuator_vector,
    sensor_vector,
)
from maglevkit.plant.linearize import Linearization, linearize
from maglevkit.plant.params import (
    Params,
    belongs,
    from_dict,
    group,
    is_group,
    leaves,
    param,
    to_dict,
)
from maglevkit.plant.theoretical import phi_table
from maglevkit.tomlfile import read_toml

MU0 = 4e-7 * math.pi  # permeability of free space, N/A^2 (sec. 2)

#: Continuous current density of the winding's rating, A/m^2: 3 A/mm^2, the usual figure
#: for a small, compact winding cooled by still air (docs/plant.md).
CONTINUOUS_DENSITY = 3.0e6

#: Peak current density of the rating, A/m^2: 10 A/mm^2 for about a second (docs/plant.md).
PEAK_DENSITY = 10.0e6


@dataclass(frozen=True)
class Coil(Params):
    """The solenoid as a circuit: ``d(L(gap) i)/dt = v - R i - e``.

    ``L(gap) = inductance + gap_inductance * gap_length / (gap_length + gap)``: an iron
    object near the core adds inductance (0 by default: an air-core coil and a magnet,
    whose permeability is that of air). ``e = back_emf * dF/di * dz/dt`` is the motional
    EMF of the force law: ``back_emf = 1`` is the EMF that energy conservation gives a law
    F(z, i) (the flux that the magnet's motion changes per metre is dF/di); a published
    model may identify another factor; 0 (the default) leaves it out.

    Defaults are ``SquareSolenoid.paper()``'s values, rounded: R of 456 turns of AWG 24,
    31.0 m at 84.2 mOhm/m at 20 C (``NOTES.md``), and its geometric self-inductance.
    :meth:`from_solenoid` takes both from any winding of the magnetics.

    The current rating (``docs/plant.md``, "The coil's current rating") is what the
    real-time safety check enforces: commands are clamped to ``peak_current``, and a run
    stops when the heat above the continuous rating, the integral of
    ``i^2 - continuous_current^2``, exceeds :attr:`i2t_budget`.
    """

    resistance: float = param(2.611, "ohm", ("positive",),
                              "winding resistance at 20 C (SquareSolenoid.paper())")
    inductance: float = param(2.031e-3, "H", ("positive",),
                              "geometric self-inductance (SquareSolenoid.paper())")
    continuous_current: float = param(0.6, "A", ("positive",),
                                      "current rating, continuous (3 A/mm^2 of 0.5 mm wire)")
    peak_current: float = param(2.0, "A", ("positive",),
                                "peak current rating (10 A/mm^2); commands are clamped to it")
    peak_time: float = param(1.0, "s", ("positive",),
                             "time allowed at the peak: I^2t budget (peak^2 - continuous^2) t")
    gap_inductance: float = param(0.0, "H", ("non_negative",),
                                  "inductance added at gap 0 by an iron object (0: constant L)")
    gap_length: float = param(1.0e-3, "m", ("positive",),
                              "the gap over which the added inductance halves")
    back_emf: float = param(0.0, "1", ("finite",),
                            "motional EMF in units of dF/di dz/dt (1: energy-consistent; 0: none)")

    def _check(self) -> None:
        if self.peak_current <= self.continuous_current:
            raise MaglevError(
                f"peak_current must be > continuous_current = {self.continuous_current!r} A; "
                f"got {self.peak_current!r}"
            )

    @classmethod
    def from_solenoid(cls, solenoid: Any, peak_time: float = 1.0) -> Coil:
        """R, L and the current rating of a :class:`maglevkit.magnetics.SquareSolenoid`.

        The rating is the wire's cross-section times :data:`CONTINUOUS_DENSITY` and
        :data:`PEAK_DENSITY`; ``peak_time`` s is allowed at the peak.
        """
        area = math.pi * solenoid.wire_diameter**2 / 4
        return cls(resistance=solenoid.resistance, inductance=solenoid.inductance,
                   continuous_current=CONTINUOUS_DENSITY * area,
                   peak_current=PEAK_DENSITY * area, peak_time=peak_time)

    @property
    def time_constant(self) -> float:
        """L / R, s."""
        return self.inductance / self.resistance

    @property
    def i2t_budget(self) -> float:
        """``(peak_current^2 - continuous_current^2) * peak_time``, A^2 s."""
        return (self.peak_current**2 - self.continuous_current**2) * self.peak_time


@dataclass(frozen=True)
class Magnet(Params):
    """The NdFeB disc magnet, uniformly magnetized along the axis (sec. 2)."""

    moment: float = param(0.2243, "A m^2", ("positive",),
                          "dipole moment as stated (Br = 0.321 T would give 0.100)")
    radius: float = param(5.0e-3, "m", ("positive",), "10 mm diameter")
    height: float = param(5.0e-3, "m", ("positive",), "5 mm height")

    @classmethod
    def from_remanence(cls, br: float = 0.321, radius: float = 5.0e-3,
                       height: float = 5.0e-3) -> Magnet:
        """The magnet whose moment is ``Br V / mu0`` (the Br-derived alternative), Br in T."""
        return cls(moment=br * math.pi * radius**2 * height / MU0, radius=radius, height=height)

    @property
    def bscale(self) -> float:
        """``mu0 M / 2`` with M = moment / volume, T: the scale of the on-axis field."""
        return MU0 * self.moment / (2.0 * math.pi * self.radius**2 * self.height)


@dataclass(frozen=True)
class Stops(Params):
    """Mechanical stops: the support below and the solenoid above, m."""

    z_min: float = param(0.0, "m", ("finite",), "the support (magnet at rest)")
    z_max: float = param(5.0e-3, "m", ("finite",), "touching the solenoid (z = h)")

    def _check(self) -> None:
        if self.z_max <= self.z_min:
            raise MaglevError(f"z_max must be > z_min = {self.z_min!r} m; got {self.z_max!r}")


@dataclass(frozen=True)
class Rig(Params):
    """The whole rig. Build with :meth:`paper`, :meth:`ideal`, :meth:`from_toml` or :meth:`with_`.

    The packed vectors for the compiled kernels come from :meth:`sensor_params`,
    :meth:`actuator_params` and :meth:`plant_params`.
    """

    mass: float = param(7.34e-3, "kg", ("positive",), "levitated object (sec. 3.1)")
    gravity: float = param(9.81, "m/s^2", ("positive",), "gravitational acceleration")
    h: float = param(5.0e-3, "m", ("positive",), "gap at rest, magnet top to solenoid (eq. 3)")
    sample_time: float = param(1.0e-3, "s", ("range", 1e-6, 0.1),
                               "sampling period Ts = L (sec. 3.3), 1 us to 0.1 s")
    delay_samples: int = param(0, "", ("integer", 0, 100),
                               "extra samples of computation delay (at most 100)")
    control_start: float = param(0.5, "s", ("non_negative",), "control starts (sec. 4)")
    design_z0: float = param(1.0e-3, "m", ("positive",),
                             "operating point the controllers are designed at "
                             "(sec. 3.2: z0 = 1 mm)")
    stops: Stops = group(Stops, "mechanical stops")
    force: ForceModel = group(ForceModel, "force law")
    coil: Coil = group(Coil, "the solenoid as a circuit")
    magnet: Magnet = group(Magnet, "the permanent magnet (the theoretical law, the Hall sensor)",
                           when={"force.law": ("theoretical",), "sensor.kind": ("hall",)})
    amplifier: Amplifier = group(Amplifier, "coil driver")
    sensor: Sensor = group(Sensor, "position sensor")
    adc: Converter = group(Converter, "A/D converter of the sensor")
    dac: Converter = group(Converter, "D/A converter of the amplifier's program input")

    def _check(self) -> None:
        if self.stops.z_max > self.h:
            raise MaglevError(
                f"stops.z_max must be <= h = {self.h!r} m (the solenoid); got {self.stops.z_max!r}"
            )
        if not self.stops.z_min < self.design_z0 < self.stops.z_max:
            raise MaglevError(
                f"design_z0 must be strictly between the stops ({self.stops.z_min:g}, "
                f"{self.stops.z_max:g}) m; got {self.design_z0!r}"
            )
        if self.force.law == "power" and not self.h - self.stops.z_max + self.force.d0 > 0:
            raise MaglevError(
                f"force.d0 must keep gap + d0 > 0 up to the upper stop (the power law is "
                f"singular at 0): h - stops.z_max + d0 = {self.h - self.stops.z_max:g} + "
                f"{self.force.d0:g} m; move stops.z_max below h or raise d0"
            )
        if self.force.law == "linear" and not self.stops.z_min <= self.force.linear_z0 < self.h:
            raise MaglevError(
                f"force.linear_z0 must be in [stops.z_min, h) = [{self.stops.z_min:g}, "
                f"{self.h:g}) m; got {self.force.linear_z0!r}"
            )
        cal = self.sensor.calibration
        if cal.z_min < self.stops.z_min or cal.z_max > self.stops.z_max:
            raise MaglevError(
                f"sensor.calibration range [{cal.z_min:g}, {cal.z_max:g}] m must lie within "
                f"the stops [{self.stops.z_min:g}, {self.stops.z_max:g}] m"
            )

    # -- presets ------------------------------------------------------------------------
    @classmethod
    def paper(cls) -> Rig:
        """The paper's rig with the documented defaults for everything it leaves open."""
        return cls()

    @classmethod
    def ideal(cls, law: str = "experimental") -> Rig:
        """The paper's rig with ideal instruments and ``law``.

        Ideal sensor (``y = z``), no noise, no A/D or D/A quantization, and an ideal
        current source without limits (the coil current equals the command at once).
        """
        return cls.paper().with_(**IDEAL_CHANGES, **{"force.law": law})

    # -- derived models -----------------------------------------------------------------
    @cached_property
    def force_law(self) -> ForceLaw:
        """The rig's force law as vectorized functions of z (m) and i (A)."""
        return ForceLaw(self.plant_params(), self.force.law)

    def linearize(self, z0: float, i0: float | None = None) -> Linearization:
        """Linearize about position ``z0`` m and current ``i0`` A (default: equilibrium).

        See :func:`maglevkit.plant.linearize.linearize`.
        """
        return linearize(self.force_law, self.mass, self.gravity, z0, i0)

    def equilibrium_current(self, z: Any) -> np.ndarray | float:
        """The current, A, that holds the magnet at ``z`` m (any shape); see
        :meth:`maglevkit.plant.force_law.ForceLaw.equilibrium_current`."""
        return self.force_law.equilibrium_current(z, self.mass * self.gravity)

    # -- packed vectors for the kernels -------------------------------------------------
    def sensor_params(self, nominal: Rig | None = None) -> np.ndarray:
        """Sensor chain vector for :func:`~maglevkit.plant.kernels.measure` (``SENSOR``).

        Parameters
        ----------
        nominal : Rig, optional
            The rig the controller's software was set up from. Its calibration polynomial
            (``SP.cal0`` .. ``SP.cal3``) replaces this rig's, so the true sensor of this rig is read
            through the nominal calibration: a model error in the sensor, the magnet or
            the calibration becomes a position error. Default: this rig's own.
        """
        sp = self._sensor_params.copy()
        if nominal is not None:
            cal = vectors.SENSOR.span("cal0", "comp")
            sp[cal] = nominal._sensor_params[cal]
        return sp

    @cached_property
    def _sensor_params(self) -> np.ndarray:
        return sensor_vector(self.sensor, self.magnet, self.adc)

    def actuator_params(self, nominal: Rig | None = None) -> np.ndarray:
        """Actuator chain vector for :func:`~maglevkit.plant.kernels.actuate` (``ACTUATOR``).

        Parameters
        ----------
        nominal : Rig, optional
            The rig the controller's software was set up from: its volts per ampere of
            command (``AP.volts_per_amp``, the nominal R over the nominal amplifier gain)
            replaces this rig's, so a coil-resistance or amplifier-gain error becomes a
            current error. The D/A, the amplifier's gain and limits stay this rig's.
            Default: this rig's own.
        """
        ap = actuator_vector(self.amplifier, self.dac, self.coil.resistance)
        if nominal is not None:
            vpa = vectors.AP.volts_per_amp
            ap[vpa] = nominal.actuator_params()[vpa]
        return ap

    @cached_property
    def output_range(self) -> tuple[float, float]:
        """The lowest and highest amplifier output the actuator chain reaches, V (voltage
        mode) or A (current mode): :func:`~maglevkit.plant.kernels.output_range` of
        :meth:`actuator_params` (``-inf``, ``inf`` without limits)."""
        lo, hi = _kernels().output_range(self.actuator_params())
        return float(lo), float(hi)

    @cached_property
    def current_range(self) -> tuple[float, float]:
        """The steady coil currents the amplifier can hold in the coil, A
        (:meth:`~maglevkit.plant.Amplifier.current_range`; ``-inf``, ``inf`` without limits)."""
        return self.amplifier.current_range(self.coil.resistance)

    def check_plant_of(self, nominal: Rig) -> Rig:
        """Check that this rig can be the true plant of controllers set up on ``nominal``.

        The controller runs at the nominal sampling period, so the two must agree on it.
        Returns this rig.

        Raises
        ------
        MaglevError
            When the sampling periods differ.
        """
        if self.sample_time != nominal.sample_time:
            raise MaglevError(
                f"the plant rig's sample_time must equal the nominal rig's "
                f"{nominal.sample_time:g} s (the controller runs at its design rate); "
                f"got {self.sample_time:g} s"
            )
        return self

    def plant_params(self) -> np.ndarray:
        """Plant vector for :func:`~maglevkit.plant.kernels.derivs` (``PLANT`` and a law block)."""
        return self._plant_params.copy()

    @cached_property
    def _plant_params(self) -> np.ndarray:
        law = self.force.law
        code = {"experimental": vectors.LAW_EXPERIMENTAL, "theoretical": vectors.LAW_TABLE,
                "linear": vectors.LAW_LINEAR, "power": vectors.LAW_POWER}.get(law)
        if law == "experimental":
            body = experimental_vector(self.force)
        elif law == "theoretical":
            body = table_vector(*phi_table(self.magnet, self.h, self.force.table_points))
        elif law == "power":
            body = power_vector(self.force)
        elif law == "table":
            code, body = file_table_vector(self.force)
        else:
            exp = self.with_(**{"force.law": "experimental"})
            lin = exp.linearize(self.force.linear_z0)
            body = linear_vector(lin.z0, lin.i0, self.mass * self.gravity, lin.K_z, lin.K_i)
        amp = self.amplifier
        head = vectors.PLANT.pack({
            "mass": self.mass, "g": self.gravity, "R": self.coil.resistance,
            "L": self.coil.inductance, "L_gap": self.coil.gap_inductance,
            "L_length": self.coil.gap_length, "back_emf": self.coil.back_emf,
            "current_tau": amp.current_time_constant if amp.mode == "current" else 0.0,
            "mode": AMPLIFIER_MODES.index(amp.mode), "law": code, "h": self.h,
        })
        return np.concatenate([head, body])

    # -- the numpy-facing API: the same kernels, over arrays ------------------------------
    def sensor_voltage(self, z: Any, i: Any = 0.0) -> np.ndarray | float:
        """Noise-free sensor output, V, at positions ``z`` m and currents ``i`` A."""
        return _map("sensor_voltage_many", self._sensor_params, z, i)

    def measure(self, z: Any, i: Any = 0.0, noise: Any = 0.0, u: Any = 0.0) -> np.ndarray | float:
        """The position the controller reads, m; ``noise`` in V at the sensor output, ``u``
        A the last current command (the feedthrough compensation's)."""
        return _map("measure_many", self._sensor_params, z, i, noise, u)

    def actuate(self, u: Any) -> np.ndarray | float:
        """Amplifier output for current commands ``u`` A: V or A by the amplifier mode."""
        return _map("actuate_many", self.actuator_params(), u)

    def derivs(self, z: Any, v: Any, i: Any, q: Any, f_ext: Any = 0.0,
               dm: Any = 0.0) -> tuple[np.ndarray | float, ...]:
        """``(dz/dt, dv/dt, di/dt)`` as in :func:`~maglevkit.plant.kernels.derivs`."""
        return _map("derivs_many", self._plant_params, z, v, i, q, f_ext, dm)

    # -- TOML ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The tree as nested dicts of plain values (the TOML file's content)."""
        return to_dict(self)

    @classmethod
    def from_dict(cls, data: Any) -> Rig:
        """Build from nested dicts; every key is required, unknown keys are errors."""
        return from_dict(cls, data)

    def to_toml_string(self, base: str | Path | None = None) -> str:
        """The rig as TOML: SI units, each value followed by its unit and meaning.

        File paths (a force table, a sensor curve) are written relative to the folder
        ``base`` when one is given (the file's own folder: :meth:`to_toml`), else absolute.
        """
        return TOML_HEADER + self.toml_body(base=base)

    def toml_body(self, prefix: str = "", base: str | Path | None = None) -> str:
        """The rig's keys and tables as TOML, without the header; with ``prefix``
        (``"rig."``) the tables are ``[rig.stops]``, ... (the rig inside another file);
        file paths relative to ``base`` when one is given."""
        return _toml_table(self, prefix, None if base is None else Path(base))

    def to_toml(self, path: str | Path) -> Path:
        """Write the rig to ``path`` as TOML (atomically); return the path.

        File paths are written relative to the file's folder, so the rig file and its
        tables move together.
        """
        return atomic.write_text(path, self.to_toml_string(Path(path).absolute().parent))

    @classmethod
    def from_toml(cls, path: str | Path) -> Rig:
        """Read a rig written by :meth:`to_toml` (or by hand: every key required).

        Raises
        ------
        MaglevError
            One line naming the file: it is missing, a directory, unreadable, too large,
            not UTF-8 text, not TOML (:func:`maglevkit.tomlfile.read_toml`), or not a
            valid rig.
        """
        data = read_toml(path, "rig file", "`maglev rig` prints one")
        _resolve_paths(cls, data, Path(path).absolute().parent)
        try:
            return cls.from_dict(data)
        except MaglevError as exc:
            raise MaglevError(f"{path}: {exc}") from None


#: Changes that make a rig's sensor ideal: ``y = z``, no noise, no A/D quantization.
IDEAL_SENSOR: dict[str, Any] = {
    "sensor.kind": "ideal",
    "sensor.noise_std": 0.0,
    "adc.quantize": False,
}
#: Changes that make a rig's actuator ideal: no D/A quantization, a current source of unit
#: gain without limits (the coil current equals the command at once).
IDEAL_ACTUATOR: dict[str, Any] = {
    "dac.quantize": False,
    "amplifier.mode": "current",
    "amplifier.current_gain": 1.0,
    "amplifier.saturate": False,
}
#: Changes that turn a rig's instruments ideal (see :meth:`Rig.ideal`).
IDEAL_CHANGES: dict[str, Any] = {**IDEAL_SENSOR, **IDEAL_ACTUATOR}

TOML_HEADER = """\
# maglevkit rig. All values are SI: m, s, kg, A, V, T, ohm, H.
# z is the magnet's upward displacement from its rest on the support; the gap is h - z.
# Every key of the chosen law, sensor and amplifier is required; `maglev rig` prints
# the defaults.
"""


def _toml_table(obj: Params, prefix: str, base: Path | None) -> str:
    lines, tables = [], []
    for f in dataclasses.fields(obj):
        if not belongs(f, obj):
            continue
        value = getattr(obj, f.name)
        if is_group(f):
            name = f"{prefix}{f.name}"
            tables.append(
                f"\n[{name}]  # {f.metadata['doc']}\n" + _toml_table(value, name + ".", base)
            )
        else:
            if isinstance(value, str) and f.metadata["rule"][0] in ("path", "curve"):
                value = Path(value).as_posix() if base is None else _relative(value, base)
            if isinstance(value, tuple):  # one line, so the comment can follow it
                text = f"{f.name} = [{', '.join(repr(float(x)) for x in value)}]"
            else:
                text = tomli_w.dumps({f.name: value}).rstrip("\n")
            unit = f.metadata["unit"]
            lines.append(f"{text}  # {unit + ', ' if unit else ''}{f.metadata['doc']}\n")
    return "".join(lines) + "".join(tables)


def _relative(path: str, base: Path) -> str:
    """``path`` relative to ``base`` where it can be (same drive), as a POSIX path."""
    try:
        return Path(os.path.relpath(path, base)).as_posix()
    except ValueError:
        return Path(path).as_posix()


def _resolve_paths(cls: type, data: Any, base: Path) -> None:
    """In a rig file's dicts, take each relative file path from the file's folder ``base``."""
    for path, f in leaves(cls):
        if f.metadata["rule"][0] not in ("path", "curve"):
            continue
        *groups, key = path.split(".")
        holder = data
        for g in groups:
            holder = holder.get(g) if isinstance(holder, dict) else None
        if isinstance(holder, dict) and isinstance(holder.get(key), str):
            holder[key] = str(base / Path(holder[key]).expanduser())


def _kernels() -> Any:
    """:mod:`maglevkit.plant.kernels`, imported on first use."""
    # lazy: Numba loads on the first kernel call (a rig is built and printed without it)
    from maglevkit.plant import kernels

    return kernels


def _map(many: str, params: np.ndarray, *args: Any) -> Any:
    """Call the ``*_many`` kernel named ``many`` on broadcast arrays; restore the shape
    (floats for scalars)."""
    arrs = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))
    shape = arrs[0].shape
    out = getattr(_kernels(), many)(params, *(np.ascontiguousarray(a.ravel()) for a in arrs))
    if out.ndim == 2:
        return tuple(float(x[0]) if not shape else x.reshape(shape) for x in out)
    return float(out[0]) if not shape else out.reshape(shape)
