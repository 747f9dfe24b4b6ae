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
