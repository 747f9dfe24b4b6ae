"""PIL's stated bound (maglevkit.firmware.agreement) in its limit cases: the late command's
input is nothing for no delay and the sampled plant's whole ZOH input for a full period;
a rig the board reads and latches as the simulator does keeps one code; a magnet that
never leaves its support adds nothing for the late command; compensation adds the half
code through the closed loop."""

from pathlib import Path

import numpy as np
import pytest

from maglevkit.control.design import default_controllers, sampled_plant
from maglevkit.control.specs import Specs
from maglevkit.experiments.paper import controller_named
from maglevkit.firmware.agreement import code_bound, late_command_input, sil_bound
from maglevkit.plant import Rig

SHIELD = Path(__file__).resolve().parents[2] / "examples" / "rigs" / "magnetoshield.toml"


@pytest.fixture(scope="module")
def shield():
    rig = Rig.from_toml(SHIELD).with_(**{"sensor.noise_std": 0.0})
    return rig, default_controllers(rig)["pd"]


def test_the_late_commands_input_between_its_limits(shield):
    rig, _ = shield
    lin = rig.linearize(3.5e-3)
    ts = rig.sample_time
    np.testing.assert_array_equal(late_command_input(lin.a, lin.b, ts, 0.0), [0.0, 0.0])
    zoh = np.asarray(sampled_plant(lin.a, lin.b, ts).B)[:, 0]
    np.testing.assert_allclose(late_command_input(lin.a, lin.b, ts, ts), zoh, rtol=1e-9)


def test_the_terms_each_add_only_where_they_apply(shield):
    rig, pd = shield
    one = code_bound(rig, 3.5e-3)
    plain = rig.with_(**{"sensor.calibration.compensation": 0.0})
    u = np.r_[np.zeros(100), np.full(400, 0.03)]  # a step at the control start
    resting = sil_bound(plain, pd, 3.5e-3, tau=2e-4, u_sil=u, z_sil=np.zeros(500))
    assert resting == one  # both magnets rest: the late command moves nothing
    later = np.r_[np.zeros(103), np.full(397, 1e-3)]  # off at 0.515 s: the step is moot
    assert sil_bound(plain, pd, 3.5e-3, tau=2e-4, u_sil=u, z_sil=later) == one
    lifted = np.r_[np.zeros(101), np.full(399, 1e-3)]  # off within the step's period
    late = sil_bound(plain, pd, 3.5e-3, tau=2e-4, u_sil=u, z_sil=lifted)
    assert late == sil_bound(plain, pd, 3.5e-3, tau=2e-4, u_sil=u) > one
    assert sil_bound(plain, pd, 3.5e-3, tau=1e-4, u_sil=u, z_sil=lifted) < late
    compensated = sil_bound(rig, pd, 3.5e-3)
    assert compensated > one  # no late term without u_sil: the half code alone


def test_a_nonlinear_law_is_linearized_at_its_operating_point_and_an_unstable_loop_has_none():
    """Feedback linearization about its operating point at 3.5 mm gives a bound of the PD's
    size (at zero state it would give 1e257 m); the literal TDC's loop at 5 ms diverges."""
    rig = Rig.from_toml(SHIELD).with_(**{"sensor.noise_std": 0.0})
    fl = controller_named(rig, "feedback-linearization", Specs())
    assert code_bound(rig, 3.5e-3) < sil_bound(rig, fl, 3.5e-3) < 1e-3
    assert sil_bound(rig, controller_named(rig, "tdc", Specs()), 3.5e-3) == float("inf")
