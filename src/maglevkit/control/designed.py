"""A rig's designed controllers kept in the design cache (:mod:`maglevkit.control.cache`),
read back without python-control.

Computing a design needs python-control (:mod:`maglevkit.control.design`); running one of
its controllers does not. :func:`kept` stores the controllers of a design as an entry of
their own beside the design, and :func:`stored` reads them, so ``maglev simulate`` with a
design already made loads neither python-control nor the design's analysis.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from maglevkit.control import cache
from maglevkit.control.base import Controller
from maglevkit.validate import positive


def inputs(rig: Any, z0: float | None, specs: Any) -> tuple:
    """What a design of ``rig`` at ``z0`` (m; ``None``: the rig's ``design_z0``) for
    ``specs`` is computed from: the rig's every value, its force law's packed data (a table
    file's contents), ``z0`` and the :class:`~maglevkit.control.specs.Specs`."""
    z0 = rig.design_z0 if z0 is None else positive("z0", z0)
    return (rig.to_toml_string(), rig.plant_params().tobytes().hex(), z0, specs)


def stored(rig: Any, z0: float | None, specs: Any) -> dict[str, Controller] | None:
    """The controllers :func:`kept` for these :func:`inputs`, by name, or ``None`` (not
    kept, or the cache off)."""
    return cache.lookup("controllers", inputs(rig, z0, specs))


def kept(rig: Any, z0: float | None, specs: Any,
         compute: Callable[[], dict[str, Controller]]) -> dict[str, Controller]:
    """``compute()`` (the design's controllers by name), kept in the cache for
    :func:`stored`; or what an earlier call kept."""
    return cache.memo("controllers", inputs(rig, z0, specs), compute)
