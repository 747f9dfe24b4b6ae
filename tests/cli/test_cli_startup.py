"""Start-up: ``maglev --help`` loads no numerical library, not even NumPy; a compile is
announced once."""

import subprocess
import sys

from numba import njit
from numba.core import event

from maglevkit.cli import _announce_compiling


def test_help_imports_no_numerical_library():
    code = (
        "import sys; from maglevkit.cli import build_parser; build_parser().format_help();"
        "print(sorted({m.split('.')[0] for m in sys.modules} & "
        "{'numpy', 'numba', 'scipy', 'control', 'matplotlib'}))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_a_compile_is_announced_once(capsys):
    note = _announce_compiling("maglev simulate")
    try:
        for k in range(2):  # two fresh functions: two compiles, one line

            @njit
            def fresh(x):
                return x + 1.0

            assert fresh(float(k)) == k + 1.0
    finally:
        event.unregister("numba:compile", note)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "compiling the numerical kernels once" in err, err
