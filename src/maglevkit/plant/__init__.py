"""The rig model: parameters, force laws, linearization, instruments, compiled kernels.

``Rig.paper()`` is the paper's rig; ``Rig.ideal()`` the same with ideal instruments.
The simulator calls :mod:`maglevkit.plant.kernels` with the vectors from
``rig.sensor_params()``, ``rig.actuator_params()`` and ``rig.plant_params()``.
"""

from maglevkit.plant.calibration import LiftoffFit, fit_liftoff, liftoff_current
from maglevkit.plant.force_law import LAWS, ForceLaw, ForceModel
from maglevkit.plant.instruments import Amplifier, Calibration, Converter, Sensor
from maglevkit.plant.linearize import Linearization, linearize
from maglevkit.plant.rig import Coil, Magnet, Rig, Stops

__all__ = [
    "LAWS",
    "Amplifier",
    "Calibration",
    "Coil",
    "Converter",
    "ForceLaw",
    "ForceModel",
    "LiftoffFit",
    "Linearization",
    "Magnet",
    "Rig",
    "Sensor",
    "Stops",
    "fit_liftoff",
    "liftoff_current",
    "linearize",
]
