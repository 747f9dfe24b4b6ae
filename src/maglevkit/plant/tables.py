"""Tables a rig file names by path: a force law F(gap, i) or phi(gap), a sensor curve v(z).

Each is a CSV in the package's one format (:mod:`maglevkit.csvfile`: ``NAME_UNIT`` header
cells, any unit of the right kind, ``#`` metadata lines), read once per file version
(path, size, modification time) and checked here, so a bad table is one error line when
the rig loads.

- **Force, phi form**: channels ``gap`` (a length) and ``phi`` (N/A): the law
  ``F = i phi(gap)``, as eq. (3) and eq. (2) are. At least 4 gaps, increasing.
- **Force, grid form**: channels ``gap``, ``current`` (A) and ``force`` (N), one row per
  node of a full grid (every gap with every current, in any order). At least 4 distinct
  gaps and 4 distinct currents.
- **Sensor curve**: channels ``z`` (a length) and ``v`` (V), the sensor's output at each
  position with the coil off. At least 4 positions, increasing.

How each is interpolated (smooth enough to linearize: a continuous first derivative, and a
continuous second within the table) is in :func:`phi_spline`, :func:`grid_spline` and
:mod:`maglevkit.plant.kernels` (``spline``, ``grid``).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass

import numpy as np

from maglevkit.csvfile import read_csv
from maglevkit.errors import MaglevError

#: The unit kinds a table's channels may be written in.
_LENGTH = ("m", "mm", "um")


@dataclass(frozen=True)
class ForceTable:
    """A tabulated force law.

    Attributes
    ----------
    form : str
        ``"phi"`` (F = i phi(gap)) or ``"grid"`` (F(gap, i)).
    gaps : ndarray (nx,)
        m, increasing.
    currents : ndarray (ny,)
        A, increasing (grid form; empty for the phi form).
    values : ndarray
        phi (nx,) in N/A, or F (nx, ny) in N, gap-major.
    """

    form: str
    gaps: np.ndarray
    currents: np.ndarray
    values: np.ndarray


def _channel(path: str, table, name: str, units: tuple[str, ...]) -> np.ndarray:
    if name not in table.columns:
        have = ", ".join(f"{n}_{u}" for n, u in table.units.items()) or "no channels"
        raise MaglevError(f"{path}: needs a {name!r} channel (e.g. {name}_{units[0]}); "
                          f"it has {have}")
    if table.units[name] not in units:
        raise MaglevError(f"{path}: channel {name!r} must be in {' or '.join(units)}; got "
                          f"{table.units[name]}")
    values = np.asarray(table.columns[name], dtype=float)
    if values.ndim != 1 or not np.all(np.isfinite(values)):
        raise MaglevError(f"{path}: channel {name!r} must hold one column of finite numbers")
    return values


def _increasing(path: str, name: str, values: np.ndarray) -> np.ndarray:
    if values.size < 4:
        raise MaglevError(f"{path}: {name} must hold at least 4 values for a cubic spline; "
                          f"got {values.size}")
    if np.any(np.diff(values) <= 0):
        raise MaglevError(f"{path}: {name} must increase from row to row")
    return values


def _read(path: str):
    if not os.path.isfile(path):
        raise MaglevError(f"{path}: no such table file")
    try:
        return read_csv(path)
    except UnicodeDecodeError:
        raise MaglevError(f"{path}: not a text (UTF-8) CSV file") from None


def _version(path: str) -> tuple[str, int, int]:
    try:
        st = os.stat(path)
    except OSError:
        return path, -1, -1
    return path, st.st_size, st.st_mtime_ns


def load_force_table(path: str) -> ForceTable:
    """The force table of file ``path`` (module docstring), read once per file version.

    Raises
    ------
    MaglevError
        For a missing file, a file that is not such a CSV, too few nodes, nodes that do
        not increase, or a grid with a node missing or given twice.
    """
    return _force_table(*_version(path))


@functools.lru_cache(maxsize=32)
def _force_table(path: str, size: int, mtime: int) -> ForceTable:
    table = _read(path)
    gaps = _channel(path, table, "gap", _LENGTH)
    if "phi" in table.columns:
        phi = _channel(path, table, "phi", ("N/A",))
        return ForceTable("phi", _increasing(path, "gap", gaps), np.zeros(0), phi)
    currents = _channel(path, table, "current", ("A",))
    force = _channel(path, table, "force", ("N",))
    xs, ix = np.unique(gaps, return_inverse=True)
    ys, iy = np.unique(currents, return_inverse=True)
    _increasing(path, "the distinct gaps", xs)
    _increasing(path, "the distinct currents", ys)
    counts = np.zeros((xs.size, ys.size), dtype=int)
    np.add.at(counts, (ix, iy), 1)
    if np.any(counts != 1):
        raise MaglevError(f"{path}: the rows must form a full grid, each (gap, current) once; "
                          f"{int(np.sum(counts == 0))} missing, {int(np.sum(counts > 1))} "
                          "given twice")
    values = np.empty((xs.size, ys.size))
    values[ix, iy] = force
    return ForceTable("grid", xs, ys, values)


def load_curve(path: str) -> tuple[np.ndarray, np.ndarray]:
    """A sensor curve file: positions z (m, increasing) and outputs v (V).

    Raises
    ------
    MaglevError
        For a missing file, a file that is not such a CSV, fewer than 4 rows, or positions
        that do not increase.
    """
    return _curve(*_version(path))


@functools.lru_cache(maxsize=32)
def _curve(path: str, size: int, mtime: int) -> tuple[np.ndarray, np.ndarray]:
    table = _read(path)
    z = _increasing(path, "z", _channel(path, table, "z", _LENGTH))
    return z, _channel(path, table, "v", ("V",))


def phi_spline(knots: np.ndarray, values: np.ndarray) -> tuple[dict[str, float], np.ndarray]:
    """A 1-D spline for :func:`maglevkit.plant.kernels.spline`: its head slots ``n`` and
    ``uniform`` by name, and its data, the knots, values and slopes (3 n,).

    The slopes are those of the not-a-knot cubic spline through the points
    (``scipy.interpolate.CubicSpline``), so the kernel's cubic Hermite interpolant is that
    spline, twice continuously differentiable; beyond the ends it continues along the end
    slopes. ``uniform`` marks equally spaced knots (to 1e-9 of a step).
    """
    # lazy: SciPy loads only when a table is splined (a rig is printed without it)
    from scipy.interpolate import CubicSpline

    slopes = CubicSpline(knots, values)(knots, 1)
    steps = np.diff(knots)
    uniform = float(np.all(np.abs(steps - steps[0]) <= 1e-9 * abs(steps[0])))
    return {"n": float(len(knots)), "uniform": uniform}, np.concatenate([knots, values, slopes])


def grid_spline(table: ForceTable) -> np.ndarray:
    """The grid law's data for :func:`maglevkit.plant.kernels.grid`: the gaps, the currents,
    then F, dF/dgap, dF/di and d2F/(dgap di) at every node (gap-major).

    The node derivatives are those of the interpolating bicubic tensor-product spline
    (``scipy.interpolate.RectBivariateSpline``, ``s = 0``: not-a-knot in each direction);
    a cubic is fixed on each cell by its corner values and derivatives, so the kernel's
    bicubic Hermite is that spline (C2 inside the grid). Beyond the grid the kernel uses the
    tangent plane at the nearest point of the grid (continuous, with continuous slopes).
    """
    # lazy: SciPy loads only when a table is splined
    from scipy.interpolate import RectBivariateSpline

    spl = RectBivariateSpline(table.gaps, table.currents, table.values, kx=3, ky=3, s=0)
    x, y = table.gaps, table.currents
    parts = [spl(x, y), spl(x, y, dx=1), spl(x, y, dy=1), spl(x, y, dx=1, dy=1)]
    return np.concatenate([x, y, *(p.ravel() for p in parts)])
