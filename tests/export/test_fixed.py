"""The fixed-point export against the Numba kernel: one update's error, a run of commands
and the closed loop, each within the bound derived from its Q formats
(:mod:`maglevkit.export.fixed`, :mod:`maglevkit.export.bound`)."""

import re
import shutil

import numpy as np
import pytest

from maglevkit.control.alternatives import full_design
from maglevkit.control.design import controller_statespace
from maglevkit.errors import MaglevError
from maglevkit.export import bound, export_c, load_c
from maglevkit.export.affine import affine_law
from maglevkit.export.c import HEADER
from maglevkit.export.fixed import fixed_law
from maglevkit.plant import Rig
from maglevkit.sim import Scenario, simulate

PAPER = ("pd", "mpd", "tdc", "tdc-obs-rate", "tdc-fd")

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no host C compiler")


def _clean_rig():
    """The paper rig with ideal converters and no noise: nothing masks the rounding."""
    return Rig.paper().with_(
        **{"adc.quantize": False, "dac.quantize": False, "sensor.noise_std": 0.0}
    )


@pytest.fixture(scope="module")
def rig():
    return _clean_rig()


@pytest.fixture(scope="module")
def controllers(rig):
    return full_design(rig).controllers()


def _plan(controller, rig):
    return fixed_law(affine_law(controller), (rig.stops.z_min, rig.stops.z_max))


def _load(tmp_path, controller, rig, precision="fixed"):
    directory = tmp_path / f"{controller.name}-{precision}"
    export_c(controller, precision=precision, rig=rig).write(directory)
    return load_c(directory)


def _readings(n=2000):
    rng = np.random.default_rng(7)
    return 1.5e-3 + 20e-6 * rng.standard_normal(n)  # about 7 A/D codes rms


def _counts(c_fixed, n):
    return c_fixed.state.view(np.int32)[0, :n].astype(float)


@pytest.mark.parametrize("name", PAPER)
def test_one_update_within_derived_error(tmp_path, rig, controllers, name):
    """From the same state, one fixed update differs from the kernel's by no more than the
    derived per-update bound, in the command and in every state member."""
    python = controllers[name]
    plan = _plan(python, rig)
    c = _load(tmp_path, python, rig)
    e_u, e_s = plan.update_errors()
    scale = np.array([2.0 ** -plan.fracs[m] for m in plan.law.names])
    columns = [python.state_names.index(m) for m in plan.law.names]
    worst_u, worst_s = 0.0, np.zeros(len(columns))
    y = _readings(500)
    c.reset(1, y[0])
    for v in y:
        state = np.zeros((1, len(python.state_names)))
        state[0, columns] = _counts(c, len(columns)) * scale
        kernel = python.copy()
        kernel.set_state(state)
        u_py = kernel.update(v, 1.5e-3)[0]
        u_c = c.update(v, 1.5e-3)[0]
        worst_u = max(worst_u, abs(u_c - u_py))
        worst_s = np.maximum(
            worst_s, np.abs(_counts(c, len(columns)) * scale - kernel.state[0, columns])
        )
    assert 0.0 < worst_u <= e_u
    for member, got in zip(plan.law.names, worst_s, strict=True):
        assert got <= e_s[member], member


@pytest.mark.parametrize("name", PAPER)
def test_commands_within_derived_bound(tmp_path, rig, controllers, name):
    """On 2000 random readings (no command limited), the fixed commands stay within the
    open-loop bound of the law's own error dynamics."""
    python = controllers[name]
    c = _load(tmp_path, python, rig)
    y = _readings()
    c.reset(1, y[0])
    u_c = np.array([c.update(v, 1.5e-3)[0] for v in y])
    kernel = python.copy()
    kernel.reset(1, y[0])
    u_py = np.array([kernel.update(v, 1.5e-3)[0] for v in y])
    plan = _plan(python, rig)
    assert np.all((u_py > plan.law.u_min) & (u_py < plan.law.u_max))
    assert 0.0 < np.max(np.abs(u_c - u_py)) <= bound.command_bound(plan, y.size)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "stated"), [("pd", 1.5e-6), ("tdc-obs-rate", 1.5e-6), ("tdc-fd", 2.5e-6)]
)
def test_closed_loop_within_derived_bound(tmp_path, rig, controllers, name, stated):
    """In closed loop for 3 s, |z_fixed - z_double| stays within the derived bound, which
    is below half an A/D code (1.5 um) for pd and tdc-obs-rate; 2.0 um for tdc-fd
    (docs/firmware.md says why)."""
    python = controllers[name]
    sc = Scenario(duration=3.0, setpoint=1.5e-3)
    fixed = simulate(rig, _load(tmp_path, python, rig), sc)
    double = simulate(rig, _load(tmp_path, python, rig, "double"), sc)
    limit = bound.position_bound(_plan(python, rig), python, rig, 1.5e-3)
    measured = float(np.max(np.abs(fixed.z - double.z)))
    assert 0.0 < measured <= limit < stated
    assert fixed.outcome[0] == "levitating"


def test_header_states_formats_and_keeps_sparsity(rig, controllers):
    """Every member and constant with its unit and scale; one multiply per coefficient of
    the law's state-space that is neither 0 nor an exact 1 (17 for TDC on the observer's
    rate); nothing included beyond <stdint.h> and <math.h>."""
    ctrl = controllers["tdc-obs-rate"]
    e = export_c(ctrl, precision="fixed", rig=rig)
    assert "int32_t mc_update_q(mc_state *s, int32_t y, int32_t r);" in e.header
    assert "mc_real mc_update(mc_state *s, mc_real y, mc_real r);" in e.header
    members = re.findall(r"^    int32_t (\w+);.*counts of 2\^-(\d+)", e.header, re.M)
    assert tuple(m for m, _ in members) == e.fields
    for text in (e.header, e.source):
        assert set(re.findall(r"#include\s+(\S+)", text)) <= {
            "<stdint.h>",
            "<math.h>",
            f'"{HEADER}"',
        }
    ss = controller_statespace(ctrl)
    keep = [ctrl.state_names.index(f) for f in e.fields]
    rows = np.vstack(
        [np.hstack([ss.A[keep][:, keep], ss.B[keep]]), np.hstack([ss.C[:, keep], ss.D])]
    )
    copies = [i for i, f in enumerate(e.fields) if f in ("y_prev", "r_prev", "u_prev")]
    counted = np.delete(rows, copies, axis=0)
    expected = int(np.sum((counted != 0.0) & (counted != 1.0)))
    update = e.source.split("int32_t mc_update_q")[1]
    assert update.count("MC_MAC_") == expected == 17
    consts = re.findall(r"#define MC_K_\w+ \d+UL /\* ([^*]+)\*/", e.source)
    assert len(consts) == 17 and all("= +K 2^-" in d or "= -K 2^-" in d for d in consts)


def test_bad_input(controllers, rig):
    with pytest.raises(MaglevError, match="precision fixed needs an affine law"):
        export_c(controllers["pid"], precision="fixed", rig=rig)
    with pytest.raises(MaglevError, match="needs the rig"):
        export_c(controllers["pd"], precision="fixed")
    ideal = full_design(Rig.ideal()).controllers()["pd"]
    with pytest.raises(MaglevError, match="finite command limits"):
        export_c(ideal, precision="fixed", rig=Rig.ideal())


def test_cli_exports_fixed(tmp_path, capsys):
    """``maglev export --precision fixed`` writes an export that loads as fixed; a law
    without a fixed form is one line and exit 2."""
    from maglevkit.cli import main

    out = tmp_path / "tdc"
    argv = ["export", "--controller", "tdc-obs-rate", "--precision", "fixed", "--out", str(out)]
    assert main(argv) == 0
    assert "(tdc-obs-rate, fixed)" in capsys.readouterr().out
    c = load_c(out)
    assert c.precision == "fixed" and c.name == "tdc-obs-rate"
    assert main(["export", "--controller", "pid", "--precision", "fixed", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "one of pd, mpd, tdc, tdc-obs-rate, tdc-fd" in err
