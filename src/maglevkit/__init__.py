"""maglevkit: a single-DOF magnetic levitation system, from the field to the closed loop.

Layers (data flows one way): ``magnetics`` -> ``plant`` -> ``control`` -> ``sim`` ->
``experiments`` -> ``report`` / ``cli``. SI units everywhere inside.
"""

from maglevkit.errors import MaglevError

__version__ = "0.1.0"

__all__ = ["MaglevError", "__version__"]
