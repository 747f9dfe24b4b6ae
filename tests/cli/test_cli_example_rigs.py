"""The published rigs of ``examples/rigs``: each loads, is designed at its own operating
point (its i0 against the value its publisher computes), and levitates from rest through
the CLI with a linear controller and a TDC variant."""

import math
from pathlib import Path

import numpy as np
import pytest

from maglevkit import exits
from maglevkit.cli import main
from maglevkit.csvfile import read_csv
from maglevkit.plant import Rig
from maglevkit.rt import RunLog

RIGS = Path(__file__).resolve().parents[2] / "examples" / "rigs"
QUANSER = RIGS / "quanser-maglev.toml"
MAGNETO = RIGS / "magnetoshield.toml"

#: How close a held run ends to its set-point, and how still it is over its last second,
#: m: a tenth of a millimetre either way is the paper's tracking band (docs/reproduction.md).
BAND = 0.1e-3


def test_quanser_operating_point_is_the_labs():
    """d_maglev_pi_piv.m: ic0 = sqrt(2 Mb g / Km) xb0 with xb0 = 6 mm, Km = 6.5308e-5."""
    rig = Rig.from_toml(QUANSER)
    lin = rig.linearize(rig.design_z0)
    xb0 = rig.h - rig.design_z0
    assert xb0 == pytest.approx(6e-3)
    assert lin.i0 == pytest.approx(math.sqrt(2 * 0.068 * 9.81 / 6.5308e-5) * 6e-3, rel=1e-12)
    assert lin.i0 == pytest.approx(0.8576, abs=1e-4)
    # The lab's open-loop pole sqrt(2 g / xb0) = 57.2 rad/s.
    assert math.sqrt(lin.a) == pytest.approx(math.sqrt(2 * 9.81 / 6e-3), rel=1e-12)


def test_magnetoshield_operating_point_follows_its_model():
    """Magneto_Nonlin_CT.m at rest: Km i0 / y0^4 = m g, y0 = 13.5 mm (Lin_identification.m)."""
    rig = Rig.from_toml(MAGNETO)
    lin = rig.linearize(rig.design_z0)
    y0 = rig.h - rig.design_z0
    assert y0 == pytest.approx(13.5e-3)
    assert lin.i0 == pytest.approx(0.74e-3 * 9.81 * y0**4 / 1.8752e-8, rel=1e-12)
    # The shield's 10 V stage holds it with room to spare: 10 V / R = 46.8 mA.
    assert lin.i0 * rig.coil.resistance < 0.5 * 10.0
    # The Hall curve meets the shield's calibrated A/D ends (HALL_LSAT 28, HALL_HSAT 631
    # of 1024 at 3.3 V) at the ground and at the top stop, within 0.1 V.
    v = rig.sensor_voltage(np.array([rig.stops.z_min, rig.stops.z_max]))
    np.testing.assert_allclose(v, [28 * 3.3 / 1024, 631 * 3.3 / 1024], atol=0.1)


@pytest.mark.parametrize(("rig", "line", "unstable"), [
    (QUANSER, "operating point z0 = 8 mm, i0 = 0.8576 A, Ts = 0.001 s", ()),
    # The literal eq. (20) at 5 ms: its sampled loop has a pole outside the unit circle.
    (MAGNETO, "operating point z0 = 3.5 mm, i0 = 0.0129 A, Ts = 0.005 s", ("tdc",)),
])
def test_design_at_the_rigs_own_operating_point(capsys, rig, line, unstable):
    assert main(["design", "--rig", str(rig)]) == 0
    out = capsys.readouterr().out
    assert line in out, out
    for name in ("pd", "mpd", "tdc", "tdc-obs-rate", "tdc-fd"):
        verdict = "UNSTABLE closed loop" if name in unstable else "stable closed loop"
        assert f"[{name}] {verdict}" in out, out


@pytest.mark.parametrize(("rig", "controller"), [
    (QUANSER, "pd"), (QUANSER, "tdc-obs-rate"), (MAGNETO, "pd"), (MAGNETO, "tdc-obs-rate"),
])
def test_levitates_from_rest_through_the_cli(capsys, tmp_path, rig, controller):
    """From rest on the support to the rig's operating point: held within BAND of it, and
    still to within BAND peak to peak over the last second (not an oscillation called
    levitating)."""
    z0 = Rig.from_toml(rig).design_z0
    argv = ["simulate", "--rig", str(rig), "--controller", controller,
            "--setpoint", f"{z0 * 1e3:g}", "--duration", "3", "--out", str(tmp_path)]
    assert main(argv) == 0
    assert "outcome: levitating" in capsys.readouterr().out
    (path,) = [p for p in tmp_path.glob("*.csv") if not p.name.endswith("-plot.csv")]
    table = read_csv(path)
    t, z = table.columns["t"], table.columns["z"]
    assert z[0] == 0.0
    last = t >= t[-1] - 1.0
    assert abs(z[-1] - z0) < BAND
    assert np.ptp(z[last]) < BAND


def test_maglev_run_lifts_the_magnetoshield_off_its_ground(capsys, tmp_path):
    """``maglev run`` (the simulated rig in real time, every safety rule on): the lift-off
    current adds the coil's feedthrough to a Hall output already at its low saturation on
    the ground, and the output stays there (the A1302 cannot go lower), so no reading is
    at the A/D's rail and the run holds z0. A reading at the rail still stops it."""
    rig = Rig.from_toml(MAGNETO)
    z0 = rig.design_z0
    base = ["run", "--rig", str(MAGNETO), "--controller", "pd", "--setpoint", f"{z0 * 1e3:g}",
            "--max-late", "1000"]
    out = tmp_path / "run.csv"
    assert main([*base, "--duration", "2.5", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "stop: completed" in text
    true = float(text.split("final true position (simulated rig): ")[1].split()[0]) * 1e-3
    assert abs(true - z0) < BAND
    log = RunLog.load(out)
    step = rig.adc.step
    assert np.all(log.raw >= rig.sensor.output_min - 6 * rig.sensor.noise_std)
    assert np.all(np.round((log.raw - rig.adc.v_min) / step) > 0)  # never code 0
    lifting = (log.time >= rig.control_start) & (log.command > 0.03)
    assert np.any(lifting & (log.raw < rig.sensor.output_min + 0.01))  # saturated, lifting
    # a sensor wire at 0 V: the rail rule trips at once
    assert main([*base, "--duration", "2.5", "--driver", "fault:adc-low@1.5",
                 "--out", str(out)]) == exits.SAFETY_STOP
    assert "stop: adc_rail" in capsys.readouterr().err
    assert RunLog.load(out).time[-1] == pytest.approx(1.5, abs=2 * rig.sample_time)
