"""Start-up: ``maglev --help`` loads no numerical library, not even NumPy; ``maglev rig``
only NumPy; a compile is announced once."""

import subprocess
import sys

import pytest
from numba import njit
from numba.core import event

from maglevkit.cli import _announce_compiling
from maglevkit.plant import Rig


def test_help_imports_no_numerical_library():
    code = (
        "import sys; from maglevkit.cli import build_parser; build_parser().format_help();"
        "print(sorted({m.split('.')[0] for m in sys.modules} & "
        "{'numpy', 'numba', 'scipy', 'control', 'matplotlib'}))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


@pytest.mark.parametrize("ideal", [False, True])
def test_rig_loads_only_numpy_and_prints_the_rig(ideal):
    """The command as run from a shell (``argv`` from ``sys.argv``): it builds and prints
    a rig without Numba, SciPy, python-control or Matplotlib, and prints the same TOML as
    the rig built in a process that has them all."""
    argv = ["maglev", "rig", *(["--ideal"] if ideal else [])]
    code = (  # the modules loaded, on stderr at exit
        "import atexit, runpy, sys; atexit.register(lambda: print(sorted("
        "{m.split('.')[0] for m in sys.modules} & "
        "{'numpy', 'numba', 'scipy', 'control', 'matplotlib'}), file=sys.stderr));"
        f"sys.argv = {argv!r}; runpy.run_module('maglevkit.cli', run_name='__main__')"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip() == "['numpy']"
    rig = Rig.ideal() if ideal else Rig.paper()
    assert done.stdout == rig.to_toml_string()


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


def test_simulate_with_its_design_kept_loads_no_python_control(tmp_path):
    """The first call designs (python-control), the second reads the kept controllers."""
    code = (
        "import sys; from maglevkit.control import cache; from maglevkit.cli import main;"
        f"cache.enable({str(tmp_path / 'designs')!r});"
        "status = main(['simulate', '--controller', 'pd', '--setpoint', '1', '--duration', "
        f"'1', '--out', {str(tmp_path / 'out')!r}]);"
        "print(status, sorted({m for m in sys.modules if m.split('.')[0] == 'control'} | "
        "{m for m in sys.modules if m in ('scipy.signal', 'matplotlib.pyplot')}))"
    )
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
            for _ in range(2)]
    for done in runs:
        assert done.returncode == 0, done.stderr
    first, second = (done.stdout.strip().splitlines()[-1] for done in runs)
    assert first.startswith("0 [") and "'control'" in first
    assert second == "0 []"
