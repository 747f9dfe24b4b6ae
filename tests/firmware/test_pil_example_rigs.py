"""``maglev pil --rig`` on the published rigs of ``examples/rigs``: the Quanser MAGLEV as
the board runs it (its output a sample after each reading, ``delay_samples = 1``) through
the emulated ATmega328P, within one A/D code of SIL; the MagnetoShield as published (5 ms,
``delay_samples = 0``, the Uno's on-chip 10-bit A/D on a 3.3 V AREF, feedthrough
compensation), on a 5 ms Timer1 period in the board's no-delay mode, within the bound
``maglevkit.firmware.agreement.sil_bound`` derives; and a period the timer cannot make is
refused in one line."""

import json
from pathlib import Path

import pytest
from firmware_helpers import needs

from maglevkit.cli import main
from maglevkit.firmware.agreement import code_bound
from maglevkit.plant import Rig

RIGS = Path(__file__).resolve().parents[2] / "examples" / "rigs"
SHIELD = RIGS / "magnetoshield.toml"

pytestmark = needs("avr", "harness")


def _pil(capsys, rig, controller, setpoint, duration):
    code = main(["pil", "--rig", str(rig), "--controller", controller, "--setpoint", setpoint,
                 "--duration", duration, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_quanser_on_the_board_is_within_a_code_of_sil(capsys, tmp_path):
    board = tmp_path / "quanser-board.toml"
    Rig.from_toml(RIGS / "quanser-maglev.toml").with_(delay_samples=1).to_toml(board)
    code, out = _pil(capsys, board, "pd", "8", "1.5")
    assert code == 0 and out["stop_reason"] == "completed" and out["overruns"] == 0
    assert out["max_abs_dz_m"] <= out["bound_m"]


@pytest.mark.parametrize("controller", ["pd", "tdc-obs-rate"])
def test_the_published_magnetoshield_levitates_on_the_board_within_the_bound(
    capsys, controller
):
    """The magnet is lifted off its ground and held at 3.5 mm, as in SIL; the two part by
    the board's whole-code compensation and its tick's time (both in the bound), by more
    than a code during the lift-off, and they settle together."""
    code, out = _pil(capsys, SHIELD, controller, "3.5", "2.5")
    assert code == 0 and out["stop_reason"] == "completed" and out["overruns"] == 0
    one_code = code_bound(Rig.from_toml(SHIELD), 3.5e-3)
    assert out["bound_m"] > one_code  # the compensation's and the tick's terms
    assert out["max_abs_dz_m"] <= out["bound_m"]
    # 5 ms: every tick, far shorter, ends in its period (cycles at 16 MHz)
    assert out["cycles_per_update"]["max"] < 80_000


def test_a_period_the_timer_cannot_make_is_refused_in_one_line(capsys, tmp_path):
    """1.0003 ms is 16004.8 cycles of 16 MHz; 12.5 ms is beyond the watchdog's reach."""
    for ts in (1.0003e-3, 12.5e-3):
        rig = tmp_path / "off-grid.toml"
        Rig.from_toml(SHIELD).with_(sample_time=ts).to_toml(rig)
        assert main(["pil", "--rig", str(rig), "--controller", "pd", "--setpoint", "3.5"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "sample_time must be from 0.1 to 10 ms" in err[0]
        assert f"got {ts * 1e3:.9g} ms" in err[0]
