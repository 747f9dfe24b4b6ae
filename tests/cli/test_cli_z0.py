"""``--z0 MM``: every command that takes ``--rig`` designs at the rig's ``design_z0`` or at
``--z0``; a bad one is one line on stderr with exit 2."""

import pytest

from maglevkit.cli import main
from maglevkit.experiments import compare, paper, reproduction
from maglevkit.plant import Rig


def test_design_defaults_to_the_rigs_operating_point(capsys, tmp_path):
    assert main(["design"]) == 0
    assert "operating point z0 = 1 mm, i0 = 0.3042 A" in capsys.readouterr().out
    rig = Rig.paper().with_(design_z0=1.5e-3).to_toml(tmp_path / "rig.toml")
    assert main(["design", "--rig", str(rig)]) == 0
    out = capsys.readouterr().out
    # Eq. (3) at the 3.5 mm gap: i0 = m g (c0 + c1 g + c2 g^2) / C.
    i0 = 7.34e-3 * 9.81 * (0.04161 + 4.7638 * 3.5e-3 + 924.5454 * 3.5e-3**2) / 0.01786
    assert f"operating point z0 = 1.5 mm, i0 = {i0:.4f} A" in out


def test_z0_overrides_the_rig_file(capsys, tmp_path):
    rig = Rig.paper().with_(design_z0=1.5e-3).to_toml(tmp_path / "rig.toml")
    assert main(["design", "--rig", str(rig), "--z0", "2"]) == 0
    assert "operating point z0 = 2 mm" in capsys.readouterr().out


class _Designed(Exception):
    """Raised by a spy once it has seen the rig a command designs on."""


@pytest.mark.parametrize("command", ["simulate", "run", "reproduce", "compare", "export"])
def test_every_command_designs_at_z0(monkeypatch, tmp_path, command):
    seen = []

    def controllers(rig, specs=None):
        seen.append(rig.design_z0)
        raise _Designed

    def reproduce(rig, plan, progress, ready=None):
        seen.append(rig.design_z0)
        raise _Designed

    def battery(names, rig, *args):
        seen.append(rig.design_z0)
        raise _Designed

    monkeypatch.setattr(paper, "controllers", controllers)
    monkeypatch.setattr(reproduction, "reproduce", reproduce)
    monkeypatch.setattr(compare, "compare", battery)
    extra = {
        "simulate": ["--controller", "pd", "--setpoint", "1", "--out", str(tmp_path)],
        "run": ["--controller", "pd", "--setpoint", "1"],
        "reproduce": ["--quick", "--out", str(tmp_path)],
        "compare": ["--quick", "--out", str(tmp_path)],
        "export": ["--controller", "pd", "--out", str(tmp_path)],
    }[command]
    with pytest.raises(_Designed):
        main([command, *extra, "--z0", "1.7"])
    assert seen == [pytest.approx(1.7e-3)]


@pytest.mark.parametrize(
    "command", ["design", "simulate", "run", "reproduce", "compare", "export"]
)
@pytest.mark.parametrize("z0", ["0", "5", "-1", "x"])
def test_a_bad_z0_is_one_line_and_exit_2(capsys, tmp_path, command, z0):
    extra = {
        "simulate": ["--controller", "pd", "--setpoint", "1", "--out", str(tmp_path)],
        "run": ["--controller", "pd", "--setpoint", "1"],
        "reproduce": ["--quick", "--out", str(tmp_path)],
        "compare": ["--quick", "--out", str(tmp_path / "c")],
        "export": ["--controller", "pd", "--out", str(tmp_path / "c")],
    }.get(command, [])
    assert main([command, *extra, f"--z0={z0}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--z0 must be" in err, err
    assert not any(tmp_path.iterdir())
