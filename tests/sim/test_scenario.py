"""Scenario validation (property-based) and the per-sample signals it builds."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from maglevkit.errors import MaglevError
from maglevkit.sim import Scenario

TS, START = 1e-3, 0.5
numbers = st.floats(allow_nan=True, allow_infinity=True)


@given(numbers)
def test_duration_must_be_finite_and_positive(x):
    if math.isfinite(x) and x > 0:
        assert Scenario(duration=x).duration == x
    else:
        with pytest.raises(MaglevError, match="^duration must be a finite number > 0"):
            Scenario(duration=x)


@given(numbers)
def test_event_times_must_lie_in_the_run(t):
    fields = ("spikes", "force_impulses", "force_steps", "mass_steps", "steps")
    for name in fields:
        if math.isfinite(t) and 0 <= t <= 2.0:
            Scenario(duration=2.0, **{name: [(t, 1e-4)]})
        else:
            with pytest.raises(MaglevError, match=rf"^{name}\[0\] must be"):
                Scenario(duration=2.0, **{name: [(t, 1e-4)]})


@given(st.lists(numbers, min_size=1, max_size=5))
def test_added_mass_must_be_finite_and_non_negative(masses):
    ok = all(math.isfinite(m) and m >= 0 for m in masses)
    if ok:
        assert Scenario(added_mass=masses).batch_size == len(masses)
    else:
        with pytest.raises(MaglevError, match=r"^added_mass(\[\d+\])? must be"):
            Scenario(added_mass=masses)


@given(st.one_of(st.integers(), st.floats(), st.text(max_size=3), st.booleans()))
def test_seeds_are_non_negative_whole_numbers(seed):
    whole = not isinstance(seed, (bool, str)) and (
        isinstance(seed, int) or (math.isfinite(seed) and float(seed).is_integer())
    )
    if whole and 0 <= seed < 2**63:
        Scenario(seed=seed)
    else:
        with pytest.raises(MaglevError, match="^seed must be a whole number"):
            Scenario(seed=seed)


@given(st.integers(1, 5), st.integers(1, 5))
def test_batch_fields_must_agree_in_length(n_setpoints, n_seeds):
    kwargs = {"setpoint": [1e-3] * n_setpoints, "seed": list(range(n_seeds))}
    if 1 in (n_setpoints, n_seeds) or n_setpoints == n_seeds:
        assert Scenario(**kwargs).batch_size == max(n_setpoints, n_seeds)
    else:
        with pytest.raises(MaglevError, match="must have 1 or .* values to match the batch"):
            Scenario(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"ramps": [(1.0, 1.0, 1e-3)]}, r"^ramps\[0\] must end after it starts"),
        ({"ramps": [(1.0, 2.0, 1e-3)], "steps": [(1.5, 1e-3)]}, r"^ramps\[0\] .* overlaps steps"),
        ({"spikes": [(1.0,)]}, r"^spikes\[0\] must be a 2-tuple"),
        ({"spikes": 3.0}, "^spikes must be a sequence of 2-tuples"),
        ({"mass_steps": [(1.0, -1e-3)]}, "^mass_steps must never make the added mass negative"),
        ({"setpoint": []}, "^setpoint must be a number or a non-empty 1-D array"),
        ({"setpoint": [1e-3, float("nan")]}, r"^setpoint\[1\] must be a finite number"),
        ({"setpoint_time": 20.0}, r"^setpoint_time must be a time in \[0, 10\] s"),
    ],
)
def test_bad_fields_are_named(kwargs, match):
    with pytest.raises(MaglevError, match=match):
        Scenario(**kwargs)


def test_default_reference_is_one_step_at_control_start():
    sig = Scenario(duration=1.0, setpoint=1.2e-3).signals(TS, START, slice(0, 1))
    r = sig.reference[0]
    assert r.shape == (1001,)
    assert np.all(r[:500] == 0) and np.all(r[500:] == 1.2e-3)


def test_steps_and_ramps_compose():
    sc = Scenario(
        duration=2.0, setpoint=[1e-3, 2e-3], steps=[(1.0, 1.5e-3)], ramps=[(1.2, 1.4, 0.5e-3)]
    )
    r = sc.signals(TS, START, slice(0, 2)).reference
    assert r.shape == (2, 2001)
    assert np.allclose(r[:, 999], [1e-3, 2e-3]) and np.allclose(r[:, 1000:1201], 1.5e-3)
    assert np.allclose(r[:, 1300], 1e-3)  # half way down the ramp
    assert np.allclose(r[:, 1400:], 0.5e-3)


def test_disturbance_and_mass_signals():
    sc = Scenario(
        duration=2.0,
        spikes=[(1.0, 3e-3)],
        force_impulses=[(1.5, 2e-4)],
        force_steps=[(1.8, -0.01)],
        added_mass=[0.0, 1e-3],
        mass_steps=[(1.2, 2.2e-3)],
    )
    sig = sc.signals(TS, START, slice(1, 2))
    assert np.flatnonzero(sig.spike[0]).tolist() == [1000] and sig.spike[0, 1000] == 3e-3
    assert sig.force[0, 1500] == pytest.approx(0.2) and sig.force[0, 1501] == 0
    assert np.all(sig.force[0, 1800:] == -0.01)
    assert sig.added_mass.shape == (1, 2001)
    assert sig.added_mass[0, 0] == 1e-3 and sig.added_mass[0, 1200] == pytest.approx(3.2e-3)


def test_event_between_samples_acts_at_the_next_sample():
    sig = Scenario(duration=1.0, spikes=[(0.7004, 1e-3)]).signals(TS, START, slice(0, 1))
    assert np.flatnonzero(sig.spike[0]).tolist() == [701]


def test_signals_are_read_only_and_kept_for_the_same_call():
    sc = Scenario(duration=1.0, setpoint=[1e-3, 2e-3], steps=[(0.8, 1.5e-3)])
    sig = sc.signals(TS, START, slice(0, 2))
    assert sc.signals(TS, START, slice(0, 2)) is sig
    with pytest.raises(ValueError, match="read-only"):
        sig.reference[0, 0] = 1.0
    twin = Scenario(duration=1.0, setpoint=[1e-3, 2e-3], steps=[(0.8, 1.5e-3)])
    for other in (sc.signals(TS, START, slice(1, 2)), twin.signals(TS, START, slice(1, 2))):
        assert other is not sig
        np.testing.assert_array_equal(other.reference, sig.reference[1:])
    assert sc.signals(TS / 2, START, slice(0, 2)).reference.shape == (2, 2001)
