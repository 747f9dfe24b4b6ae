"""Software in the loop: an exported controller, compiled on the host, as a ``Controller``.

:func:`load_c` compiles ``DIR/maglev_controller.c`` with the system C compiler (``$CC``,
default ``cc``; C99, ``-O2 -ffp-contract=off`` so no multiply-add is fused and a double
export repeats the Numba kernel bit for bit) together with a small shim, loads it with
:mod:`ctypes`, and returns a :class:`CController`. Its kernel is a Numba function that calls
the C ``mc_update`` through ctypes, so the simulator's compiled loop, the real-time runner
and :meth:`Controller.update` run the C code itself.

The state array of a :class:`CController` is the C struct's storage: ``(n, w)`` float64
words, ``w = ceil(sizeof(mc_state) / 8)``, named ``mc_state[0]``, ... It can be copied and
restored like any controller's state; for a double export word k is struct member k.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from maglevkit.control.base import Controller
from maglevkit.errors import MaglevError
from maglevkit.export.c import HEADER, SOURCE

#: The compiler flags of a SIL build.
CFLAGS = (
    "-std=c99",
    "-O2",
    "-ffp-contract=off",
    "-fPIC",
    "-shared",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-pedantic",
)

_SHIM = f"""\
#include "{HEADER}"

double sil_update(void *s, double y, double r)
{{
    return (double)mc_update((mc_state *)s, (mc_real)y, (mc_real)r);
}}

void sil_reset(void *s, double y0) {{ mc_reset((mc_state *)s, (mc_real)y0); }}
unsigned sil_state_size(void) {{ return (unsigned)sizeof(mc_state); }}
const char *sil_precision(void) {{ return MC_PRECISION; }}
const char *sil_name(void) {{ return MC_NAME; }}
double sil_sample_time(void) {{ return MC_SAMPLE_TIME; }}
double sil_u_min(void) {{ return (double)MC_U_MIN; }}
double sil_u_max(void) {{ return (double)MC_U_MAX; }}
"""


def compiler() -> str:
    """The host C compiler: ``$CC`` or ``cc``.

    Raises
    ------
    MaglevError
        If it is not on the PATH.
    """
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise MaglevError(f"a C compiler is needed for SIL: {cc!r} is not on the PATH (set CC)")
    return cc


def build_shared(sources: list[Path], include: Path, out: Path) -> Path:
    """Compile C ``sources`` (with ``-I include``) into the shared library ``out``.

    Raises
    ------
    MaglevError
        With the compiler's first error line when the build fails.
    """
    cmd = [compiler(), *CFLAGS, f"-I{include}", "-o", str(out), *map(str, sources), "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        first = next((ln for ln in done.stderr.splitlines() if "error" in ln), done.stderr)
        raise MaglevError(f"the exported C in {include} does not compile: {first.strip()}")
    return out


class CController(Controller):
    """An exported controller compiled on the host; built by :func:`load_c`.

    Attributes
    ----------
    name : str
        ``MC_NAME`` of the export (the controller it came from).
    precision : str
        ``"double"``, ``"float"`` or ``"fixed"``: the export's ``MC_PRECISION``.
    directory : pathlib.Path
        Where the export was loaded from.

    Notes
    -----
    Parameters: ``u_min, u_max`` (A), the export's command limits (for the simulator's
    saturation outcome). No reference-model slots are exposed.
    """

    limit_columns = (0, 1)
    _reset_fn: Any = None
    _limits: tuple[float, float] = (0.0, 0.0)

    def _param_matrix(self) -> np.ndarray:
        return np.array([self._limits])

    def _initial_state(self, y0: np.ndarray) -> np.ndarray:
        state = np.zeros((y0.size, len(self.state_names)))
        for k, y in enumerate(y0):
            type(self)._reset_fn(state[k].ctypes.data, float(y))
        return state


def _bind(lib: ctypes.CDLL, name: str, restype: Any, *argtypes: Any) -> Any:
    fn = getattr(lib, name)
    fn.restype, fn.argtypes = restype, list(argtypes)
    return fn


def load_c(directory: str | os.PathLike) -> CController:
    """Compile and load the export in ``directory`` as a controller (reset at 0 m).

    Parameters
    ----------
    directory : path-like
        Holds ``maglev_controller.h`` and ``maglev_controller.c`` (``maglev export``).

    Returns
    -------
    CController
        A new subclass per load, whose kernel calls this library's ``mc_update``.

    Raises
    ------
    MaglevError
        If the files are missing or do not compile.
    """
    src = Path(directory)
    for name in (HEADER, SOURCE):
        if not (src / name).is_file():
            raise MaglevError(f"--controller c:DIR needs {name} in {src} (maglev export)")
    work = Path(tempfile.mkdtemp(prefix="maglev-sil-"))
    try:
        shim = work / "maglev_sil.c"
        shim.write_text(_SHIM, encoding="utf-8")
        lib = ctypes.CDLL(str(build_shared([src / SOURCE, shim], src, work / "sil.so")))
    finally:
        shutil.rmtree(work, ignore_errors=True)  # the loaded library stays mapped
    update = _bind(
        lib, "sil_update", ctypes.c_double, ctypes.c_void_p, ctypes.c_double, ctypes.c_double
    )
    reset = _bind(lib, "sil_reset", None, ctypes.c_void_p, ctypes.c_double)
    words = -(-_bind(lib, "sil_state_size", ctypes.c_uint)() // 8)
    precision = _bind(lib, "sil_precision", ctypes.c_char_p)().decode()

    @njit
    def kernel(p, s, y, r):
        return update(s.ctypes.data, y, r)

    cls = type(
        "CController",
        (CController,),
        {
            "name": _bind(lib, "sil_name", ctypes.c_char_p)().decode(),
            "kernel": kernel,
            "state_names": tuple(f"mc_state[{k}]" for k in range(words)),
            "_reset_fn": reset,
            "_lib": lib,
            "_limits": (
                _bind(lib, "sil_u_min", ctypes.c_double)(),
                _bind(lib, "sil_u_max", ctypes.c_double)(),
            ),
        },
    )
    ctrl = cls(_bind(lib, "sil_sample_time", ctypes.c_double)())
    ctrl.precision = precision
    ctrl.directory = src
    ctrl.reset()
    return ctrl
