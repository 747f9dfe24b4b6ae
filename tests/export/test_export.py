"""The exported C against the Python controllers: random sequences, trajectories, float bound.

The SIL ladder: the same inputs through the Numba kernel and through the exported C
compiled on the host. Double precision must agree to 1e-9 A on random readings and to
1e-12 m in closed loop (it is measured to agree bit for bit); single precision within the
bound derived in :func:`float_bound` from the linearized loop.
"""

import re
import shutil

import numpy as np
import pytest

from maglevkit.control.alternatives import AFFINE, full_design, operating_point
from maglevkit.errors import MaglevError
from maglevkit.export import bound, export_c, load_c
from maglevkit.export.c import HEADER, SOURCE
from maglevkit.plant import Rig
from maglevkit.sim import Scenario, simulate

PAPER = ("pd", "mpd", "tdc", "tdc-obs-rate", "tdc-fd")
ALTERNATIVES = ("pid", "gain-scheduled", "feedback-linearization", "sliding-mode", "lqg")
NAMES = PAPER + ALTERNATIVES

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no host C compiler")


@pytest.fixture(scope="module")
def paper_controllers():
    return full_design(Rig.paper()).controllers()


@pytest.fixture(scope="module")
def ideal_controllers():
    return full_design(Rig.ideal()).controllers()


def _load(tmp_path, controller, precision):
    directory = tmp_path / f"{controller.name}-{precision}"
    export_c(controller, precision=precision).write(directory)
    return load_c(directory)


def _commands(controller, y, r):
    controller.reset(1, y[0])
    return np.array([controller.update(v, r)[0] for v in y])


@pytest.mark.parametrize("name", NAMES)
def test_random_sequence_matches_kernel(tmp_path, paper_controllers, name):
    """On 2000 random readings around the operating range, the double C gives the Python
    kernel's command to 1e-9 A (the requirement); the measured difference is 0."""
    python = paper_controllers[name]
    c = _load(tmp_path, python, "double")
    rng = np.random.default_rng(7)
    y = 1.5e-3 + 0.5e-3 * rng.standard_normal(2000)
    u_py = _commands(python.copy(), y, 1.5e-3)
    u_c = _commands(c, y, 1.5e-3)
    assert c.name == name and c.precision == "double"
    assert np.max(np.abs(u_c - u_py)) <= 1e-9
    assert np.array_equal(u_c, u_py)  # bit for bit: -ffp-contract=off, same operation order


def test_closed_loop_double_matches_python(tmp_path, paper_controllers):
    """``simulate`` with the C controller repeats the Python run to 1e-12 m (paper rig:
    Hall sensor, quantized converters, voltage amplifier)."""
    sc = Scenario(duration=1.5, setpoint=1.5e-3)
    for name in ("pd", "tdc-obs-rate", "feedback-linearization", "lqg"):
        ref = simulate(Rig.paper(), paper_controllers[name], sc)
        got = simulate(Rig.paper(), _load(tmp_path, paper_controllers[name], "double"), sc)
        assert np.max(np.abs(got.z - ref.z)) <= 1e-12
        assert got.outcome[0] == ref.outcome[0] == "levitating"


def injection_l1(controller, rig, fields):
    """The closed loop's l1 gains at 1.5 mm (:func:`maglevkit.export.bound.injection_l1`),
    a nonlinear law linearized about its operating point there."""
    affine = controller.name in PAPER + AFFINE
    about = None if affine else operating_point(controller, 1.5e-3)
    return bound.injection_l1(controller, rig, fields, 1.5e-3, about)


def float_bound(controller, c_double, c_float, rig, y, r):
    """The derived bound on |z_float - z_double|, m.

    Each float update rounds the command and every state member; to first order the
    position error is the sum over those error channels of ``||h_j||_1 max |e_j|``
    (:func:`injection_l1`), where ``e_j`` is one update's rounding: the float update from the
    double state rounded to float, minus the double update, measured along the double run's
    readings ``y``. A factor 2 covers the plant's nonlinearity (K_i varies by about 20 %
    over 1-2 mm) and the second-order terms.
    """
    n = len(c_double.state_names)
    c_double.reset(1, y[0])
    e_u, e_s = 0.0, np.zeros(n)
    for v in y:
        before = c_double.state
        c_float.set_state(_as_float_state(before, c_float))
        u_f = c_float.update(v, r)[0]
        u_d = c_double.update(v, r)[0]
        e_u = max(e_u, abs(u_f - u_d))
        s_f = c_float.state.view(np.float32)[0, :n].astype(float)
        e_s = np.maximum(e_s, np.abs(s_f - c_double.state[0]))
    fields = export_c(controller).fields
    l1_u, l1_s = injection_l1(controller, rig, fields)
    return 2.0 * (l1_u * e_u + sum(l1_s[f] * e for f, e in zip(fields, e_s, strict=True)))


def _as_float_state(double_state, c_float):
    words = np.zeros((1, len(c_float.state_names)))
    words.view(np.float32)[0, : double_state.shape[1]] = double_state[0]
    return words


@pytest.mark.parametrize("name", ("pd", "tdc-obs-rate", *ALTERNATIVES))
def test_float_within_derived_bound(tmp_path, ideal_controllers, name):
    """Single precision on the ideal rig (no quantization to mask it) stays within the
    derived bound: measured 3.4e-10 m within 3.4e-8 m (pd), 8.4e-9 m within 9.8e-7 m
    (tdc-obs-rate), over 3 s; the nonlinear laws' bound is from their linearization at
    the set-point."""
    rig = Rig.ideal()
    python = ideal_controllers[name]
    sc = Scenario(duration=3.0, setpoint=1.5e-3)
    c_double, c_float = _load(tmp_path, python, "double"), _load(tmp_path, python, "float")
    ref = simulate(rig, c_double, sc)
    got = simulate(rig, c_float, sc)
    bound = float_bound(python, c_double, c_float, rig, ref.y[0], 1.5e-3)
    measured = float(np.max(np.abs(got.z - ref.z)))
    assert 0.0 < measured <= bound
    assert bound < 1.5e-6  # below half an A/D code (about 3 um): float is enough on a board


def test_header_interface_and_named_constants(paper_controllers):
    """The fixed interface, one state struct, every gain a named constant with its unit and
    source, nothing but <math.h> included, no dynamic memory."""
    e = export_c(paper_controllers["tdc-fd"], precision="float", rig_label="my-rig.toml")
    assert "typedef float mc_real;" in e.header
    assert "void mc_reset(mc_state *s, mc_real y0);" in e.header
    assert "mc_real mc_update(mc_state *s, mc_real y, mc_real r);" in e.header
    assert e.header.count("typedef struct") == 1 and "my-rig.toml" in e.source
    for text in (e.header, e.source):
        includes = set(re.findall(r"#include\s+(\S+)", text))
        assert includes <= {"<math.h>", f'"{HEADER}"'}
        assert not re.search(r"\b(malloc|free|calloc|printf)\b", text)
    consts = re.findall(r"static const mc_real MC_(\w+) = [^;]+;\n\s+/\* ([^*]+)\*/", e.source)
    assert {"K1", "K2", "INV_B_BAR", "ALPHA"} <= {n for n, _ in consts}
    assert all("; from " in doc for _, doc in consts)
    # float multiplies by the reciprocal of B_bar; double divides, as the kernel does
    inv = re.search(r"MC_INV_B_BAR = \(mc_real\)([^;]+);", e.source).group(1)
    b_bar = paper_controllers["tdc-fd"].values["b_bar"][0]
    assert float(inv) == 1.0 / b_bar and "B_BAR(x) ((x) * MC_INV_B_BAR)" in e.source
    d = export_c(paper_controllers["tdc-fd"], precision="double")
    assert "B_BAR(x) ((x) / MC_B_BAR)" in d.source and "INV_B_BAR" not in d.source
    assert e.fields == ("y_prev", "v_fd", "a_fd", "x_m", "v_m", "r_prev", "u_prev")
    # the force law's inverse: <math.h>'s float functions in a float export; tables as arrays
    f = export_c(paper_controllers["pid"], precision="float")
    assert "#define MC_POW powf" in f.source and "#define MC_COPYSIGN copysignf" in f.source
    assert set(re.findall(r"#include\s+(\S+)", f.source)) == {"<math.h>", f'"{HEADER}"'}
    gs = export_c(paper_controllers["gain-scheduled"])
    nodes = int(paper_controllers["gain-scheduled"].values["nodes"][0])
    assert re.search(rf"static const mc_real MC_KP\[{nodes}\] = \{{", gs.source)


def test_float_literals_are_float(paper_controllers):
    """A float export computes in float: no bare double literal in its code."""
    e = export_c(paper_controllers["mpd"], precision="float")
    code = e.source.split("static mc_real mc_limit")[1]
    assert not re.search(r"(?<![\w(])\d+\.\d*(?![\w)])", code)


def test_bad_input(tmp_path, paper_controllers):
    with pytest.raises(MaglevError, match="precision"):
        export_c(paper_controllers["pd"], precision="half")
    with pytest.raises(MaglevError, match="maglev_controller.h"):
        load_c(tmp_path)
    (tmp_path / HEADER).write_text("#error broken\n")
    (tmp_path / SOURCE).write_text("int x;\n")
    with pytest.raises(MaglevError, match="does not compile"):
        load_c(tmp_path)
