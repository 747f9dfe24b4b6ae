"""Designs kept on disk between commands, keyed by what they are computed from.

A design is a pure function of its numeric inputs (the linearization, the limits, the
:class:`~maglevkit.control.design.Specs`) and of the code that computes it. :func:`memo`
stores its result under a digest of both: the inputs' ``repr`` (exact for floats) and
:func:`code_digest`, the content of every module of :data:`SOURCES` and the versions of
the numerical libraries. An edit of any of those modules, or another NumPy, SciPy or
python-control, gives new keys, so an old entry is never read again.

The cache is off until :func:`enable` (the ``maglev`` command turns it on; a library call
computes afresh). The folder is ``$MAGLEV_CACHE_DIR``, else ``$XDG_CACHE_HOME/maglevkit``,
else ``~/.cache/maglevkit``. An entry that cannot be read (damaged, or from classes that
changed) is computed again and replaced; a folder that cannot be written leaves the
result uncached. At most :data:`MAX_ENTRIES` entries are kept, the oldest go first.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import pickle
import sys
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

from maglevkit.atomic import atomic_path
from maglevkit.errors import MaglevError

#: The package's folders whose modules a design depends on ("" is the top level: errors,
#: validate, layout, units, ...), relative to the package.
SOURCES: tuple[str, ...] = ("", "control", "plant")

#: The libraries whose version is part of every key.
LIBRARIES: tuple[str, ...] = ("numpy", "scipy", "control", "numba")

#: The most entries the folder keeps.
MAX_ENTRIES = 256

#: The folder while the cache is on (:func:`enable`), else ``None``.
_folder: Path | None = None


def default_folder() -> Path:
    """``$MAGLEV_CACHE_DIR``, else ``$XDG_CACHE_HOME/maglevkit``, else ``~/.cache/maglevkit``."""
    if os.environ.get("MAGLEV_CACHE_DIR"):
        return Path(os.environ["MAGLEV_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "maglevkit"


def enable(folder: str | os.PathLike | None = None) -> None:
    """Keep designs in ``folder`` (default :func:`default_folder`) from now on."""
    global _folder
    _folder = Path(folder) if folder is not None else default_folder()


def disable() -> None:
    """Compute every design afresh from now on."""
    global _folder
    _folder = None


#: The package's folder.
PACKAGE = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=4)
def code_digest(root: Path = PACKAGE) -> str:
    """SHA-256 (hex) of the modules of :data:`SOURCES` under ``root`` (names and contents),
    the Python version and the versions of :data:`LIBRARIES`."""
    h = hashlib.sha256(sys.version.encode())
    for name in LIBRARIES:
        h.update(f"{name}={metadata.version(name)}".encode())
    for folder in SOURCES:
        for path in sorted((root / folder).glob("*.py")):
            h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def key(kind: str, inputs: Any) -> str:
    """The entry name of ``kind`` computed from ``inputs`` (whose ``repr`` is exact) by the
    code of :func:`code_digest`."""
    text = f"{kind}\0{inputs!r}\0{code_digest()}"
    return f"{kind}-{hashlib.sha256(text.encode()).hexdigest()[:32]}"


def lookup(kind: str, inputs: Any) -> Any:
    """The result stored for ``(kind, inputs)`` by an earlier :func:`memo`, or ``None``
    (none stored, an entry that cannot be read, or the cache off)."""
    if _folder is None:
        return None
    path = _folder / f"{key(kind, inputs)}.pickle"
    with contextlib.suppress(OSError, pickle.UnpicklingError, EOFError, AttributeError,
                             ImportError, IndexError, TypeError, ValueError):
        with path.open("rb") as f:
            return pickle.load(f)
    return None


def memo(kind: str, inputs: Any, compute: Callable[[], Any]) -> Any:
    """``compute()``, or the result stored for ``(kind, inputs)`` by an earlier call.

    Without :func:`enable`, always ``compute()``. ``compute`` must not return ``None``.
    """
    if _folder is None:
        return compute()
    found = lookup(kind, inputs)
    if found is not None:
        return found
    path = _folder / f"{key(kind, inputs)}.pickle"
    result = compute()
    with contextlib.suppress(OSError, MaglevError):
        with atomic_path(path) as tmp:
            tmp.write_bytes(pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL))
        _prune(_folder)
    return result


def _prune(folder: Path) -> None:
    """Remove the oldest entries beyond :data:`MAX_ENTRIES`."""
    entries = sorted(folder.glob("*.pickle"), key=lambda p: p.stat().st_mtime_ns)
    for old in entries[: max(0, len(entries) - MAX_ENTRIES)]:
        old.unlink(missing_ok=True)
