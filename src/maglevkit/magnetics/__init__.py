"""Magnetics of section 2: fields of straight filaments, the square solenoid, the magnet.

Coordinates: origin at the solenoid's centre, z up; SI units (m, A, T, N). See
``docs/magnetics.md`` for the model, its discretization and its accuracy.
"""

from maglevkit.magnetics.coils import SquareSolenoid
from maglevkit.magnetics.forces import axial_force_per_amp, centres_on_axis, magnet_force
from maglevkit.magnetics.magnets import CylinderMagnet
from maglevkit.magnetics.segments import segment_field, segment_field_gradient

__all__ = [
    "CylinderMagnet",
    "SquareSolenoid",
    "axial_force_per_amp",
    "centres_on_axis",
    "magnet_force",
    "segment_field",
    "segment_field_gradient",
]
