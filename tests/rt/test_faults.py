"""One test per trip of the safety check and per error, through the fault-injecting driver.

Each asserts the stop reason, the samples from the fault to its trip (0 for a fault seen
at once; the stated time for a timed rule), that the tripping sample is the last logged
and wrote 0 A with no read after it, that the last write is 0 A, that ``close`` was
called once, the log's length, and the exit status.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from maglevkit import exits
from maglevkit.experiments.paper import controllers
from maglevkit.plant import Rig
from maglevkit.rt import FakeClock, FaultyIO, SafetyOptions, SimulatedIO, parse_faults, run, safety
from maglevkit.rt.faults import Fault

PAPER = Rig.paper()
SETPOINT = 1.5e-3
FAULT_SAMPLE = 1000  # every fault starts at 1.0 s, the read of sample 1000 (read no. 1001)


@pytest.fixture(scope="module")
def designed():
    return controllers(PAPER, None)


def _run(ctrl, faults, rig=PAPER, options=None, duration=3.0):
    clock = FakeClock()
    io = FaultyIO(SimulatedIO(rig, clock, seed=1), rig, clock, parse_faults(faults))
    limits = safety.limits(rig, options)
    log = run(ctrl, io, rig, lambda t: SETPOINT if t >= rig.control_start else 0.0, duration,
              clock=clock, limits=limits)
    return log, io


def _stopped_safely(log, io, reason, delay):
    """The contract of every stop; ``delay`` samples from the fault's first read to the trip."""
    assert log.stop_reason == reason, (log.stop_reason, log.error)
    assert exits.for_reason(log.stop_reason) == exits.SAFETY_STOP
    assert io.reads - io.fault_read == delay
    assert log.time.size == io.reads  # one row per read, the tripping sample included
    if reason != "write_error":  # there the row holds the command whose write failed
        assert log.command[-1] == 0.0
    assert io.last_write == 0.0 and io.last_write_read == io.reads  # 0 A, no read after it
    assert io.closes == 1 and io.io.closed
    assert log.time[-1] == pytest.approx((FAULT_SAMPLE + delay) * PAPER.sample_time)
    assert np.any(log.command[:-1] > 0.2)  # it was levitating


@pytest.mark.parametrize(
    ("fault", "reason"),
    [
        ("nan@1", "bad_reading"),
        ("inf@1", "bad_reading"),
        ("text@1", "bad_reading"),
        ("adc-low@1", "adc_rail"),
        ("adc-high@1", "adc_rail"),
        ("sensor-low@1", "out_of_span"),
        ("spike=3@1", "out_of_span"),  # 1.5 + 3 mm reads beyond what the sensor can give
        ("stall@1", "overrun"),
        ("read-error@1", "read_error"),
        ("watchdog@1", "watchdog"),
    ],
)
def test_a_fault_seen_at_once(designed, fault, reason):
    log, io = _run(designed["pd"], fault)
    _stopped_safely(log, io, reason, 0)
    if fault in ("nan@1", "text@1", "read-error@1"):
        assert math.isnan(log.raw[-1]) and math.isnan(log.reading[-1])  # not a position
    if fault == "inf@1":
        assert log.raw[-1] == math.inf and math.isnan(log.reading[-1])


def test_a_bad_window_reading(designed):
    opts = SafetyOptions(window=(-1e-3, 2.2e-3))
    log, io = _run(designed["pd"], "spike=1@1", options=opts)
    _stopped_safely(log, io, "out_of_window", 0)
    assert log.reading[-1] > 2.2e-3


def test_a_frozen_reading(designed):
    log, io = _run(designed["pd"], "freeze@1")
    # From sample 1000 on, its reading repeats: the 51st sample of one code trips
    # (frozen_samples = 50); with noise, the sample before may have read that code too.
    codes = [safety.reading_code(PAPER.sensor_params(), v) for v in log.raw]
    run = 1
    while codes[-1 - run] == codes[-1]:
        run += 1
    assert run == 51
    delay = io.reads - io.fault_read
    assert delay in (49, 50)
    _stopped_safely(log, io, "frozen", delay)


def test_a_sensor_pinned_at_its_upper_rail_reads_the_support(designed):
    # The magnet flies to the face while the reading says "on the support".
    log, io = _run(designed["pd"], "sensor-high@1")
    _stopped_safely(log, io, "at_support", 1501)
    assert io.z == PAPER.stops.z_max
    assert np.max(log.command) == PAPER.coil.peak_current  # clamped to the peak


@pytest.mark.parametrize(("name", "setpoint"), [("tdc", 1.5e-3), ("pd", 4e-3)])
def test_the_magnet_stuck_at_the_face(designed, name, setpoint):
    """The paper's TDC, and PD asked for a set-point beyond the sensor's reach."""
    clock = FakeClock()
    io = FaultyIO(SimulatedIO(PAPER, clock, seed=1), PAPER, clock, ())
    log = run(designed[name], io, PAPER, lambda t: setpoint if t >= 0.5 else 0.0, 5.0,
              clock=clock)
    assert log.stop_reason == "at_face" and io.z == PAPER.stops.z_max
    lim = safety.limits(PAPER)
    # The fault is the first of the samples that read the face while the coil carried more
    # than the face's hold current; the trip is the (stop_samples + 1)-th in a row.
    codes = np.array([safety.reading_code(PAPER.sensor_params(), v) for v in log.raw])
    current = np.r_[0.0, log.command[:-1]]  # the coil current while each reading was taken
    at_face = (np.abs(codes - (lim.face_code + lim.face_slope * current)) <= lim.face_width) & (
        current > lim.face_current
    )
    assert at_face[-1] and not np.all(at_face)
    first = len(at_face) - np.argmin(at_face[::-1])  # the fault's sample
    assert len(at_face) - first == lim.stop_samples + 1
    assert log.time.size == io.reads and log.command[-1] == 0.0
    assert io.last_write == 0.0 and io.last_write_read == io.reads and io.closes == 1
    assert log.time[-1] < 5.0 and exits.for_reason(log.stop_reason) == exits.SAFETY_STOP


def test_the_current_budget(designed):
    # A 2 mm spike drives tdc-fd's command to its limit; at peak_time 0.05 s the budget,
    # (2^2 - 0.6^2) * 0.05 = 0.182 A^2 s, is spent within about 50 samples.
    rig = PAPER.with_(**{"coil.peak_time": 0.05})
    log, io = _run(designed["tdc-fd"], "spike=2@1", rig=rig)
    delay = io.reads - io.fault_read
    _stopped_safely(log, io, "current_budget", delay)
    assert 45 <= delay <= 60
    assert np.max(log.command) == rig.coil.peak_current
    heat = np.sum(np.maximum(log.command**2 - 0.36, 0.0)) * rig.sample_time
    assert heat == pytest.approx(rig.coil.i2t_budget, abs=0.01)


def test_the_peak_clamp_saves_a_run(designed):
    """The same spike on the default rig: the clamp holds tdc-fd at 2 A and it recovers
    (unclamped, the simulator has it hit the solenoid)."""
    log, io = _run(designed["tdc-fd"], "spike=2@1")
    assert log.stop_reason == "completed" and np.max(log.command) == 2.0
    assert abs(io.z - SETPOINT) < 0.1e-3


def test_a_write_that_keeps_failing_reports_the_first_error(designed):
    log, io = _run(designed["pd"], "write-error@1")
    _stopped_safely(log, io, "write_error", 0)
    first, _, then = log.error.partition("; then ")
    assert first.startswith("OSError: injected write fault") and then  # the 0 A write failed too


def test_a_close_that_fails(designed):
    log, io = _run(designed["pd"], "close-error@0", duration=1.0)
    assert log.stop_reason == "close_error" and "injected close fault" in log.error
    assert io.closes == 1 and io.last_write == 0.0 and log.time.size == 1001 == io.reads
    assert exits.for_reason(log.stop_reason) == exits.SAFETY_STOP


def test_a_bad_command():
    class NaNController:
        """Commands NaN from 1 s on."""

        def copy(self):
            return self

        def reset(self, n, y):
            self.k = 0

        def update(self, y, r):
            self.k += 1
            return np.array([math.nan if self.k > 500 else 0.3])

    clock = FakeClock()
    io = FaultyIO(SimulatedIO(PAPER, clock, seed=1), PAPER, clock, ())
    log = run(NaNController(), io, PAPER, SETPOINT, 2.0, clock=clock)
    assert log.stop_reason == "bad_command" and log.time.size == 1001 == io.reads
    assert log.command[-1] == 0.0 and io.closes == 1
    assert io.last_write == 0.0 and io.last_write_read == io.reads
    assert exits.for_reason(log.stop_reason) == exits.SAFETY_STOP


def test_parse_faults_and_its_errors():
    assert parse_faults("nan@1, spike=-1.5@2") == (Fault("nan", 1.0), Fault("spike", 2.0, -1.5))
    for text, words in (
        ("boom@1", "fault must be one of"),
        ("nan", "KIND@S"),
        ("nan=3@1", "takes no value"),
        ("stall=-1@1", "stall value"),
        ("nan@-1", "fault time"),
        ("spike=x@1", "number"),
    ):
        with pytest.raises(ValueError, match=words):
            parse_faults(text)


def test_a_controller_that_fails_before_the_first_sample():
    """Its error at the warm-up (e.g. a compiled controller that cannot run) is a stop like
    any other: the driver, already open, gets 0 A and one close; the log is empty."""

    class Broken:
        def copy(self):
            return self

        def reset(self, n, y):
            raise RuntimeError("no kernel")

    clock = FakeClock()
    io = FaultyIO(SimulatedIO(PAPER, clock, seed=1), PAPER, clock, ())
    log = run(Broken(), io, PAPER, SETPOINT, 1.0, clock=clock)
    assert log.stop_reason == "software_error" and "RuntimeError: no kernel" in log.error
    assert log.time.size == 0 and io.reads == 0
    assert io.last_write == 0.0 and io.writes == 1 and io.closes == 1
    assert exits.for_reason(log.stop_reason) == exits.SAFETY_STOP


def test_a_signal_before_the_first_sample(designed):
    """A signal that arrives between the driver's construction and the loop (deferred by
    ``maglev run`` from the construction on) stops the run at its first sample."""
    import os
    import signal

    from maglevkit import signals

    clock = FakeClock()
    io = FaultyIO(SimulatedIO(PAPER, clock, seed=1), PAPER, clock, ())
    with signals.deferred():
        os.kill(os.getpid(), signal.SIGTERM)
        log = run(designed["pd"], io, PAPER, SETPOINT, 1.0, clock=clock)
    assert log.stop_reason == "terminated" and log.time.size == 0 and io.reads == 0
    assert io.last_write == 0.0 and io.closes == 1
    assert exits.for_reason(log.stop_reason) == exits.SIGTERM


def test_a_magnetoshield_sensor_pinned_at_the_grounds_reading():
    """The MagnetoShield's sensor pinned at its lowest output reads as the support (the
    magnet flies to the face). The PD holds the current just above the lift-off current
    and the noise dips it below on some samples: counting the samples at the support from
    the log by the rule's statement (up with the current above the hold current, down
    without, 0 off the support), the trip is the first sample where the count passes
    stop_samples; a count that restarted on every dip would never have got there."""
    rig = Rig.from_toml(Path(__file__).parents[2] / "examples" / "rigs" / "magnetoshield.toml")
    clock = FakeClock()
    io = FaultyIO(SimulatedIO(rig, clock, seed=1), rig, clock, parse_faults("sensor-low@2"))
    lim = safety.limits(rig)
    log = run(controllers(rig, None)["pd"], io, rig,
              lambda t: 3.5e-3 if t >= rig.control_start else 0.0, 5.0, clock=clock,
              limits=lim)
    assert log.stop_reason == "at_support" and io.z == rig.stops.z_max
    assert log.command[-1] == 0.0 and io.last_write == 0.0 and io.closes == 1
    codes = np.array([safety.reading_code(rig.sensor_params(), v) for v in log.raw])
    current = np.r_[0.0, log.command[:-1]]  # the coil current while each reading was taken
    at = np.abs(codes - (lim.support_code + lim.support_slope * current)) <= lim.support_width
    counts = at & (current > lim.support_current)
    run_now, ups = 0, []
    for a, c in zip(at, counts, strict=True):
        ups.append(run_now := (run_now + 1 if c else max(run_now - 1, 0)) if a else 0)
    ups = np.array(ups)
    assert np.argmax(ups > lim.stop_samples) == len(ups) - 1  # the trip: the first to pass
    assert np.all(at[io.fault_read - 1:]) and not np.all(counts[io.fault_read - 1:])
    after = counts[io.fault_read - 1:]
    streaks = np.diff(np.r_[-1, np.flatnonzero(~after), after.size]) - 1
    assert np.max(streaks) < lim.stop_samples  # no stop_samples counts in a row
