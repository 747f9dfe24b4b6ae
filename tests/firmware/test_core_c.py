"""The firmware core built for the host, against the Python side it mirrors.

- the C receiver and the Python :class:`~maglevkit.rt.protocol.Reader` on the same random
  byte streams (valid frames, mutated, truncated, duplicated, reordered, garbage): the
  same messages and the same counters, and neither fails;
- the C safety check and :func:`maglevkit.rt.safety.check` on the same fault sequences:
  the same reason at the same sample;
- the core's step and host link: hello, configure, start, telemetry, the host-loop
  timeout and stop.
"""

import ctypes

import numpy as np
import pytest
from firmware_helpers import needs

from maglevkit.firmware import stop_bands
from maglevkit.rt import protocol, safety
from maglevkit.rt.protocol import MESSAGES, Reader, encode

pytestmark = needs("host")

_COUNTS = protocol.DROPS + ("accepted", "lost", "overflow")


class Counts(ctypes.Structure):
    _fields_ = [(name, ctypes.c_uint32) for name in _COUNTS]


@pytest.fixture(scope="module")
def core(host_core):
    lib = ctypes.CDLL(str(host_core))
    lib.host_rx_stream.restype = ctypes.c_uint32
    lib.host_safety.restype = ctypes.c_uint32
    lib.host_receive.restype = ctypes.c_uint32
    lib.host_tick.restype = ctypes.c_uint16
    lib.host_position.restype = ctypes.c_float
    lib.host_dac_code.restype = ctypes.c_uint16
    lib.host_position.argtypes = [ctypes.c_uint16]
    lib.host_dac_code.argtypes = [ctypes.c_float]
    return lib


def c_parse(core, data: bytes):
    out = ctypes.create_string_buffer(32 * (len(data) // 2 + 1))
    counts = Counts()
    n = core.host_rx_stream(data, len(data), out, len(data) // 2 + 1, ctypes.byref(counts))
    by_code = {m.code: m for m in MESSAGES.values()}
    msgs = []
    for k in range(n):
        rec = out.raw[32 * k : 32 * k + 32]
        fields = by_code[rec[0]].body.unpack(rec[4 : 4 + rec[3]])
        msgs.append(repr((by_code[rec[0]].name, rec[1] | rec[2] << 8, fields)))
    return msgs, {name: getattr(counts, name) for name in _COUNTS}


def py_parse(data: bytes):
    r = Reader()
    got = r.feed(data)
    msgs = [repr((m.name, m.seq, tuple(m.fields.values()))) for m in got]  # nan == nan
    return msgs, dict(r.counts)


def random_stream(rng):
    """Frames of random types and sequence numbers, then damaged the ways a link damages
    them: bytes flipped, dropped (truncation), frames repeated and swapped, garbage."""
    frames = []
    seq = int(rng.integers(0, 65536))
    for _ in range(int(rng.integers(1, 12))):
        m = list(MESSAGES.values())[int(rng.integers(0, len(MESSAGES)))]
        version, code, size = protocol.VERSION, m.code, m.body.size
        odd = rng.random()
        if odd < 0.05:  # well formed, but from another protocol version
            version = int(rng.integers(2, 256))
        elif odd < 0.10:  # an unknown type, or a body of the wrong size
            code = int(rng.integers(0x09, 0x80)) if odd < 0.075 else code
            size = (size + int(rng.integers(1, 5))) % (protocol.MAX_BODY + 1)
        body = bytes(rng.integers(0, 256, size, dtype=np.uint8))
        raw = protocol.HEADER.pack(version, code, seq) + body
        seq = (seq + int(rng.integers(1, 4))) & 0xFFFF
        frames.append(protocol.cobs.encode(raw + protocol.CRC.pack(protocol.crc16(raw))) + b"\0")
    for _ in range(int(rng.integers(0, 3))):
        i, j = rng.integers(0, len(frames), 2)
        frames[i], frames[j] = frames[j], frames[i]  # reorder
    if rng.random() < 0.3:
        frames.insert(int(rng.integers(0, len(frames))), frames[0])  # duplicate
    wire = bytearray(b"".join(frames))
    for _ in range(int(rng.integers(0, 4))):
        kind = rng.integers(0, 3)
        pos = int(rng.integers(0, len(wire) + 1))
        if kind == 0 and pos == len(wire):
            continue
        if kind == 0:
            wire[pos] ^= 1 << int(rng.integers(0, 8))
        elif kind == 1:
            del wire[pos : pos + int(rng.integers(1, 6))]
        else:
            wire[pos:pos] = bytes(rng.integers(0, 256, int(rng.integers(1, 50)), dtype=np.uint8))
    return bytes(wire)


#: Streams the differential fuzz runs (in the default suite).
FUZZ_STREAMS = 3000


def test_c_and_python_receivers_agree_on_damaged_streams(core):
    rng = np.random.default_rng(2026)
    accepted = dropped = 0
    totals = dict.fromkeys(protocol.DROPS, 0)
    for _ in range(FUZZ_STREAMS):
        wire = random_stream(rng)
        c_msgs, c_counts = c_parse(core, wire)
        p_msgs, p_counts = py_parse(wire)
        assert c_msgs == p_msgs
        assert c_counts == p_counts
        accepted += p_counts["accepted"]
        dropped += sum(p_counts[k] for k in protocol.DROPS)
        for k in protocol.DROPS:
            totals[k] += p_counts[k]
    assert accepted > 1000 and dropped > 1000  # both paths well exercised
    assert all(totals[k] > 0 for k in protocol.DROPS)  # every kind of drop


def c_safety(core, codes, commands, elapsed):
    """The host build's fs_check over whole A/D codes (a board's readings)."""
    n = len(codes)
    f = ctypes.c_float * n
    reasons = (ctypes.c_uint8 * n)()
    writes = f()
    whole = (ctypes.c_uint16 * n)(*(int(c) for c in codes))
    m = core.host_safety(whole, f(*commands), f(*elapsed), n, reasons, writes)
    return list(reasons[:m]), list(writes[:m])


def py_safety(lim, codes, commands, elapsed):
    """rt.safety.check over the same samples, with the limits and inputs as the board
    holds them (in float)."""
    lim, f32 = stop_bands.board_limits(lim), np.float32
    state, reasons, writes = safety.initial_state(), [], []
    for c, u, e in zip(codes, commands, elapsed, strict=True):
        state, reason, w = safety.check(lim, state, float(c), float(f32(u)), float(f32(e)))
        reasons.append(reason)
        writes.append(w)
        if reason:
            break
    return reasons, writes


def fault_sequences(lim):
    """(name, codes, commands, elapsed): one per rule, and a healthy run."""
    ts = lim.sample_time
    mid = round((lim.span_lo + lim.span_hi) / 2) + 0.0
    face = round(lim.face_code + lim.face_slope * 0.5)  # the reading at the face at 0.5 A
    n = 40
    seqs = {
        "healthy": ([mid + (k % 3) for k in range(n)], [0.3] * n, [ts] * n),
        "overrun": ([mid] * 5, [0.3] * 5, [ts] * 4 + [lim.max_gap * 1.5]),
        "adc_rail": ([mid, mid, 0.0], [0.3] * 3, [ts] * 3),
        "out_of_span": ([mid, np.floor(lim.span_lo) - 3.0], [0.3] * 2, [ts] * 2),
        "bad_command": ([mid, mid + 1], [0.3, np.inf], [ts] * 2),
        "clamped": ([mid + (k % 2) for k in range(6)], [5.0] * 6, [ts] * 6),
        # 1.7 A: the budget is not spent on a whole sample (at the peak it is, and there
        # the board's float sum and the double of Python may fall either side of the tie)
        "current_budget": (
            [mid + (k % 2) for k in range(3000)],
            [1.7] * 3000,
            [ts] * 3000,
        ),
        "at_face": (
            [face + k % 2 for k in range(lim.stop_samples + 5)],
            [0.5] * (lim.stop_samples + 5),
            [ts] * (lim.stop_samples + 5),
        ),
    }
    if lim.frozen_samples:
        seqs["frozen"] = (
            [mid] * (lim.frozen_samples + 5),
            [0.3] * (lim.frozen_samples + 5),
            [ts] * (lim.frozen_samples + 5),
        )
    return seqs


@pytest.mark.parametrize("noisy", [False, True])
def test_c_and_python_safety_agree_on_fault_sequences(core, board_rig, noisy, tmp_path):
    """The host build carries the noise-free board rig's limits; the noisy rig's limits (with
    the frozen rule on) are checked through a second host build."""
    if noisy:
        from maglevkit.control.design import default_controllers
        from maglevkit.firmware.build import build

        rig = board_rig.with_(**{"sensor.noise_std": 1e-3})
        lib = build(default_controllers(rig)["pd"], rig, tmp_path, ("host",)).host_library
        core = ctypes.CDLL(str(lib))
        core.host_safety.restype = ctypes.c_uint32
    else:
        rig = board_rig
    lim = safety.limits(rig)
    seqs = fault_sequences(lim)
    assert ("frozen" in seqs) == noisy
    for name, (codes, commands, elapsed) in seqs.items():
        c_reasons, c_writes = c_safety(core, codes, commands, elapsed)
        p_reasons, p_writes = py_safety(lim, codes, commands, elapsed)
        assert c_reasons == p_reasons, name
        np.testing.assert_allclose(c_writes, p_writes, rtol=1e-6, err_msg=name)
        expected = {"healthy": 0, "clamped": 0}.get(name, safety.REASONS.get(name))
        assert p_reasons[-1] == expected, name


def test_c_and_python_safety_agree_on_random_walks(core, board_rig):
    """Random walks of the code over the span, its edges and both stops, with commands
    within and beyond the continuous rating: the C check's shortcuts for a healthy sample
    (fs_init's calm codes and cool commands) give the Python rules' reason and write."""
    lim = safety.limits(board_rig)
    rng = np.random.default_rng(11)
    centres = (
        lim.span_lo,
        lim.span_hi,
        lim.support_code,
        lim.face_code,
        (lim.span_lo + lim.span_hi) / 2,
    )
    seen = set()
    for k in range(240):
        n = 25
        start = np.round(centres[k % 5] + rng.uniform(-60.0, 60.0))
        codes = start + np.cumsum(rng.integers(-4, 5, n))
        amps = (0.6, 1.2, 2.5)[k % 3]
        commands = np.round(rng.uniform(-amps, amps, n), 3)
        c_reasons, c_writes = c_safety(core, codes, commands, [lim.sample_time] * n)
        p_reasons, p_writes = py_safety(lim, codes, commands, [lim.sample_time] * n)
        assert c_reasons == p_reasons, (k, codes, commands)
        np.testing.assert_allclose(c_writes, p_writes, rtol=1e-6, err_msg=str(k))
        seen.add(p_reasons[-1])
    # held at each stop by the current written before, the code wandering in the band
    n = lim.stop_samples + 5
    for at, slope, width in (
        (lim.support_code, lim.support_slope, lim.support_width),
        (lim.face_code, lim.face_slope, lim.face_width),
    ):
        commands = np.round(rng.uniform(0.4, 0.6, n), 3)
        held = np.concatenate([[0.5], commands[:-1]])
        codes = np.round(at + slope * held + rng.uniform(-0.8, 0.8, n) * width)
        c_reasons, _ = c_safety(core, codes, commands, [lim.sample_time] * n)
        assert c_reasons == py_safety(lim, codes, commands, [lim.sample_time] * n)[0]
        seen.add(c_reasons[-1])
    names = {v: n for n, v in safety.REASONS.items()}
    assert {names[r] for r in seen} >= {"ok", "out_of_span", "at_face", "at_support"}, seen


def _reply(core, data: bytes):
    out = ctypes.create_string_buffer(512)
    n = core.host_receive(data, len(data), out, 512)
    return Reader().feed(out.raw[:n])


def _tick(core, code):
    out = ctypes.create_string_buffer(64)
    n = ctypes.c_uint8()
    dac = core.host_tick(code, 0, out, ctypes.byref(n))
    msgs = Reader().feed(out.raw[: n.value])
    return dac, msgs[0] if msgs else None


def test_core_onboard_run(core, board_rig):
    core.host_init(0)
    hello = _reply(core, encode("hello", 0))[0]
    assert hello.name == "hello_reply" and hello.fields["controller"].rstrip(b"\0") == b"pd"
    assert hello.fields["period_us"] == 1000 and hello.fields["adc_bits"] == 12
    acks = _reply(core, encode("start", 1))  # not configured yet: rejected
    assert acks[0].fields["status"] == 1
    cfg = encode("configure", 2, mode=0, control_start=2, n_samples=4, setpoint=1.5e-3)
    assert [m.fields["status"] for m in _reply(core, cfg + encode("start", 3))] == [0, 0]
    code = 3000
    samples = [_tick(core, code) for _ in range(5)]
    tel = [m.fields for _, m in samples]
    assert [t["sample"] for t in tel] == [0, 1, 2, 3, 4]
    assert tel[0]["command"] == 0.0 and tel[2]["command"] > 0.0  # control from sample 2
    assert tel[2]["dac_code"] == core.host_dac_code(ctypes.c_float(tel[2]["command"]))
    assert tel[4]["stop_reason"] == safety.REASONS["completed"] and samples[4][0] == 0
    y = core.host_position(code)
    sp = board_rig.sensor_params()
    from maglevkit.plant import kernels

    v = sp[kernels.SP.adc_lo] + code * (sp[kernels.SP.adc_hi] - sp[kernels.SP.adc_lo]) / 4096
    assert y == np.float32(kernels.calibrate(sp, v, 0.0))  # the simulator's, rounded once


def test_core_host_mode_timeout_and_stop(core):
    from maglevkit.firmware.header import HOST_TIMEOUT_PERIODS

    core.host_init(0)
    cfg = encode("configure", 0, mode=1, control_start=0, n_samples=0, setpoint=0.0)
    _reply(core, cfg + encode("start", 1))
    _, reading = _tick(core, 3000)
    assert reading.name == "reading" and reading.fields["sample"] == 0
    _reply(core, encode("command", 2, sample=0, current=0.25))
    _, m = _tick(core, 3000)
    assert m.name == "reading"
    stale = encode("command", 3, sample=0, current=0.9)  # for an old reading: ignored
    _reply(core, stale)
    reasons = []
    for _ in range(HOST_TIMEOUT_PERIODS + 2):
        dac, m = _tick(core, 3000)
        reasons.append(m.fields.get("stop_reason", 0) if m else None)
        if m is not None and m.name == "telemetry":
            break
    assert m.fields["stop_reason"] == protocol.FIRMWARE_STOPS_BY_NAME["host_timeout"]
    assert m.fields["command"] == 0.0
    assert len(reasons) == HOST_TIMEOUT_PERIODS + 1  # held for the stated periods, then 0 A
    core.host_init(0)
    _reply(core, cfg + encode("start", 1))
    _tick(core, 3000)
    _reply(core, encode("stop", 2))
    dac, m = _tick(core, 3000)
    assert m is None  # stopped: the board writes 0 A and sends nothing more
