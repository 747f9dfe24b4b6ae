"""The board's feedthrough compensation (``sensor.calibration.compensation``), on the
MagnetoShield's sensor: the firmware core built for the host reads the position of the A/D
code less ``round(gamma i)``, ``i`` the command it wrote at the previous sample, where the
simulator calibrates ``v - comp i`` volts (:func:`maglevkit.plant.kernels.calibrate`)."""

import ctypes
from pathlib import Path

import numpy as np
import pytest
from firmware_helpers import needs

from maglevkit.control.design import default_controllers
from maglevkit.firmware.build import build
from maglevkit.firmware.header import compensation, position_table, rig_header
from maglevkit.plant import Rig, kernels
from maglevkit.rt import safety
from maglevkit.rt.protocol import Reader, encode

RIGS = Path(__file__).resolve().parents[2] / "examples" / "rigs"


@pytest.fixture(scope="module")
def rig():
    """The MagnetoShield's sensor as the board runs it: 1 kHz, one sample of delay, no
    sensor noise."""
    base = Rig.from_toml(RIGS / "magnetoshield.toml")
    return base.with_(delay_samples=1, sample_time=1e-3, **{"sensor.noise_std": 0.0})


def _volts(sp, code):
    step = (sp[kernels.SP.adc_hi] - sp[kernels.SP.adc_lo]) / sp[kernels.SP.adc_levels]
    return sp[kernels.SP.adc_lo] + code * step, step


def test_the_table_covers_every_shift_a_clamped_command_makes(rig):
    sp, lim = rig.sensor_params(), safety.limits(rig)
    gamma, reach = compensation(rig, lim)
    _, step = _volts(sp, 0.0)
    assert gamma == pytest.approx(-4.887 / (3.3 / 1024))  # the rig file's V/A in codes
    assert reach >= abs(gamma) * lim.peak_current
    first, table = position_table(rig, lim, reach)
    plain_first, plain = position_table(rig, lim)
    shifts = np.round(gamma * np.array([-lim.peak_current, lim.peak_current]))
    assert first <= max(1.0, plain_first - np.max(np.abs(shifts)))
    assert first + table.size - 1 >= plain_first + plain.size - 1 + np.max(np.abs(shifts))
    # Each entry is the simulator's calibration of its code's voltage.
    for k in (0, table.size // 2, table.size - 1):
        v, _ = _volts(sp, first + k)
        assert table[k] == np.float32(kernels.calibrate(sp, v, 0.0))
    header = rig_header(rig, "magnetoshield")
    assert "#define MR_COMPENSATION 1" in header
    assert "#define MR_COMPENSATION 0" in rig_header(
        rig.with_(**{"sensor.calibration.compensation": 0.0}), "no compensation")


def _tick(core, code):
    out = ctypes.create_string_buffer(64)
    n = ctypes.c_uint8()
    core.host_tick(code, 0, out, ctypes.byref(n))
    return Reader().feed(out.raw[: n.value])[0].fields


@needs("host")
def test_the_board_reads_the_compensated_code(rig, tmp_path):
    """An onboard run of PD on a walk of codes: each command is the Python controller's on
    the table's position of ``code - round(gamma i)``, and that reading is within half a
    code of the simulator's calibration with the same previous command."""
    pd = default_controllers(rig)["pd"]
    lib = ctypes.CDLL(str(build(pd, rig, tmp_path, ("host",)).host_library))
    lib.host_tick.restype = ctypes.c_uint16
    lib.host_position.restype = ctypes.c_float
    lib.host_position.argtypes = [ctypes.c_uint16]
    lib.host_receive.restype = ctypes.c_uint32
    sp, lim = rig.sensor_params(), safety.limits(rig)
    gamma, _ = compensation(rig, lim)
    setpoint, n = rig.design_z0, 200
    lib.host_init(0)
    cfg = encode("configure", 1, mode=0, control_start=2, n_samples=n, setpoint=setpoint)
    wire = cfg + encode("start", 2)
    lib.host_receive(wire, len(wire), ctypes.create_string_buffer(256), 256)
    # codes of the magnet near z0 (the calibrated span), so no safety rule trips
    v0 = float(kernels.sensor_voltage(sp, setpoint, rig.equilibrium_current(setpoint)))
    _, step = _volts(sp, 0.0)
    rng = np.random.default_rng(3)
    codes = np.round(v0 / step + np.cumsum(rng.integers(-3, 4, n))).astype(int)
    ctrl = pd.copy()
    written, largest = 0.0, 0.0
    for k, code in enumerate(codes):
        shifted = int(code - np.round(gamma * np.float32(written)))
        y = float(lib.host_position(shifted))
        v, _ = _volts(sp, code)
        exact = float(kernels.calibrate(sp, v, written))
        half = abs(float(kernels.calibrate(sp, v + step / 2, written)) - exact)
        assert abs(y - exact) <= half * 1.001 + 1e-9
        if k == 0:
            ctrl.reset(1, y)
        u = float(ctrl.update(y, setpoint)[0]) if k >= 2 else 0.0
        tel = _tick(lib, int(code))
        assert tel["stop_reason"] == 0
        assert tel["command"] == pytest.approx(u, rel=1e-4, abs=1e-7), k
        written = float(np.clip(tel["command"], -lim.peak_current, lim.peak_current))
        largest = max(largest, abs(np.round(gamma * written)))
    assert largest >= 10  # the compensation moved the reading by many codes
