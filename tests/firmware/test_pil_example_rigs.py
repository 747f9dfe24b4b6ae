"""``maglev pil --rig`` on the published rigs of ``examples/rigs``: the Quanser MAGLEV as
the board runs it (its output a sample after each reading, ``delay_samples = 1``) through
the emulated ATmega328P, within one A/D code of SIL; the MagnetoShield as published
(``delay_samples = 0``, 10-bit A/D, 5 ms) is refused in one line, since the board latches
its output a sample late at 1 kHz with a 12-bit A/D."""

import json
from pathlib import Path

from firmware_helpers import needs

from maglevkit.cli import main
from maglevkit.plant import Rig

RIGS = Path(__file__).resolve().parents[2] / "examples" / "rigs"

pytestmark = needs("avr", "harness")


def test_quanser_on_the_board_is_within_a_code_of_sil(capsys, tmp_path):
    board = tmp_path / "quanser-board.toml"
    Rig.from_toml(RIGS / "quanser-maglev.toml").with_(delay_samples=1).to_toml(board)
    assert main(["pil", "--rig", str(board), "--controller", "pd", "--setpoint", "8",
                 "--duration", "1.5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["stop_reason"] == "completed" and out["overruns"] == 0
    assert out["max_abs_dz_m"] <= out["bound_m"]


def test_the_published_magnetoshield_is_refused_in_one_line(capsys):
    assert main(["pil", "--rig", str(RIGS / "magnetoshield.toml"), "--controller", "pd",
                 "--setpoint", "3.5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "delay_samples must be 1" in err[0]


def test_a_rig_sampled_off_the_boards_rate_is_refused_in_one_line(capsys, tmp_path):
    """The MagnetoShield with the board's delay but its own 5 ms period: the boards tick at
    1 kHz, so the firmware would run its 5 ms design at 1 ms without a word."""
    board = tmp_path / "shield-delayed.toml"
    Rig.from_toml(RIGS / "magnetoshield.toml").with_(delay_samples=1).to_toml(board)
    assert main(["pil", "--rig", str(board), "--controller", "pd", "--setpoint", "3.5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sample_time must be 0.001 s" in err[0] and "got 0.005 s" in err[0]
