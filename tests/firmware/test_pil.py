"""PIL: the ATmega328P firmware in simavr, in lockstep with the plant, against SIL.

The same exported code (fixed point, as the AVR build uses by default) runs on the host in
the simulator (SIL) and on the emulated processor (PIL), from rest, with the set-point
stepped to 1.5 mm at the control start. The board samples and latches on its timer's grid,
one sample of delay, as the board rig says. Required: the true positions agree within one
A/D code of position (about 3.3 um) over at least 2 s of emulated time; measured: they
agree exactly (0 m): the converters act on the same grid, the integer update gives the
host's bits (the AVR's multiply is assembly, the host's its C reference), and the integer
D/A scaling the simulator's codes.
"""

import numpy as np
import pytest
from firmware_helpers import needs

from maglevkit.firmware.agreement import code_bound
from maglevkit.firmware.emulator import F_CPU
from maglevkit.firmware.pil import pil

pytestmark = needs("avr", "harness")


@pytest.mark.parametrize("name", ["pd", "tdc-obs-rate"])
def test_pil_agrees_with_sil(tmp_path, board_rig, board_controllers, name):
    r = pil(board_rig, board_controllers[name], duration=2.0, workdir=tmp_path)
    assert r.stop_reason == "completed"
    assert r.z_pil.size == 2001 and np.all(np.isfinite(r.z_pil))
    assert abs(r.z_pil[-1] - 1.5e-3) < 0.7e-3  # it levitates (PD keeps its offset)
    assert r.max_abs_dz_m <= r.bound_m
    assert r.bound_m == pytest.approx(code_bound(board_rig, 1.5e-3)) and 2e-6 < r.bound_m < 4e-6
    assert r.overruns == 0 and r.cycles.size >= 2000
    assert r.cycles.max() < F_CPU // 1000  # every tick ends within its period
    assert all(v == 0 for k, v in r.dropped.items() if not k.endswith(("accepted", "lost")))
    # the same integers, bit for bit; the telemetry carries them as float
    np.testing.assert_array_equal(r.u_pil, r.u_sil.astype(np.float32))


def test_pil_tdc_fixed_agrees_with_sil(tmp_path, board_rig, board_controllers):
    """The paper's literal TDC (eq. 20) in fixed point: on this rig it does not hold the
    set-point (it rises to the coil's face, as the double law does in simulation), but the
    board follows SIL exactly."""
    r = pil(board_rig, board_controllers["tdc"], duration=2.0, workdir=tmp_path)
    assert r.max_abs_dz_m <= r.bound_m and r.z_pil.size == 2001
    np.testing.assert_array_equal(r.u_pil, r.u_sil.astype(np.float32))
    assert r.overruns == 0 and r.cycles.max() < F_CPU // 1000
