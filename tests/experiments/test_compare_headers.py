"""``maglev compare``'s column headers name the battery's own numbers: the paper's battery
keeps the paper's words ("3 mm spike", "+2.2 g", "worst of 1/1.5/2 mm"); the battery mapped
to the MagnetoShield (scale 0.375 about its 3.5 mm) names its mapped steps, spike and mass
in the leaderboard and in the JSON."""

from pathlib import Path

from maglevkit.experiments.compare import COLUMNS, Battery, Result
from maglevkit.plant import Rig
from maglevkit.plant.rigmap import RigMap
from maglevkit.report.compare import leaderboard_table

SHIELD = Path(__file__).resolve().parents[2] / "examples" / "rigs" / "magnetoshield.toml"


def _result(battery):
    rows = {"pd": {c.key: None for c in COLUMNS}}
    return Result(("pd",), rows, {"pd": {}}, {"pd": {}}, battery, 0)


def test_the_papers_battery_keeps_the_papers_headers():
    assert Battery().headers() == {c.key: c.header for c in COLUMNS}
    headers = Battery().headers()
    assert headers["spike_mm"].startswith("3 mm spike") and headers["load_um"].startswith("+2.2 g")
    assert headers["settling_s"] == "settling (worst of 1/1.5/2 mm)"


def test_a_mapped_battery_names_its_own_values():
    rig = Rig.from_toml(SHIELD)
    m = RigMap.to(rig)
    assert abs(m.scale - 0.375) < 1e-12  # the paper's 1 mm room below its design point
    battery = Battery().for_rig(rig)
    headers = battery.headers()
    # z0 + s (z - 1 mm) for the paper's 1, 1.5, 2 mm steps; 3 mm x s; 2.2 g x the mass ratio
    assert headers["settling_s"] == "settling (worst of 3.5/3.688/3.875 mm)"
    assert headers["spike_mm"] == "1.125 mm spike: deviation"
    ratio = rig.mass / Rig.paper().mass
    assert headers["load_um"] == f"+{2.2 * ratio:.3g} g: |e_ss|"
    table = leaderboard_table(_result(battery))
    assert any(h.startswith("1.125 mm spike") for h in table.header)
    assert not any("3 mm spike" in h or "2.2 g" in h or "1/1.5/2" in h for h in table.header)
    json_headers = {c["key"]: c["header"] for c in _result(battery).to_dict()["columns"]}
    assert json_headers == headers
