"""The controller protocol: state round trips, batches, anti-windup, validation."""

import math

import numpy as np
import pytest
from control_helpers import PD_ARGS, TDC_ARGS, TS
from hypothesis import given, settings
from hypothesis import strategies as st

from maglevkit.control import PD, TDC, ModelFollowingPD
from maglevkit.errors import MaglevError


def make(kind, **over):
    if kind == "pd":
        return PD(TS, **{**PD_ARGS, **over})
    if kind == "mpd":
        return ModelFollowingPD(TS, **{**PD_ARGS, **over})
    return TDC(
        TS, **{**TDC_ARGS, **over}, estimator="difference" if kind == "tdc-fd" else "observer"
    )


KINDS = ["pd", "mpd", "tdc", "tdc-fd"]
Y = 1e-3 + 1e-4 * np.sin(np.arange(50) / 7.0)


def warmed(kind):
    """A controller of ``kind`` after 20 updates from a reset at 1 mm."""
    c = make(kind)
    c.reset(1, 1e-3)
    for y in Y[:20]:
        c.update(y, 1.2e-3)
    return c


@pytest.mark.parametrize("kind", KINDS)
def test_state_read_copy_reset_round_trip(kind):
    c = warmed(kind)
    saved, twin = c.state, c.copy()
    a = [c.update(y, 1.2e-3)[0] for y in Y[20:]]
    b = [twin.update(y, 1.2e-3)[0] for y in Y[20:]]
    c.set_state(saved)
    again = [c.update(y, 1.2e-3)[0] for y in Y[20:]]
    assert a == b == again
    c.reset(1, 1e-3)
    fresh = make(kind)
    fresh.reset(1, 1e-3)
    np.testing.assert_array_equal(c.state, fresh.state)


@pytest.mark.parametrize("kind", KINDS)
def test_fresh_state_is_the_reset_state_and_leaves_the_controller_alone(kind):
    c = warmed(kind)
    saved, params = c.state, c.params.copy()
    y0 = [0.9e-3, 1e-3, 1.1e-3]
    fresh = c.fresh_state(3, y0)
    np.testing.assert_array_equal(c.state, saved)
    np.testing.assert_array_equal(c.params, params)
    c.reset(3, y0)
    np.testing.assert_array_equal(c.state, fresh)
    assert fresh.flags.c_contiguous and fresh.dtype == float
    fresh[:] = np.nan  # the caller's own array
    assert np.isfinite(c.state).all()
    with pytest.raises(MaglevError, match="n must match"):
        make(kind, u_max=[2.0, 2.5]).fresh_state(3)


@pytest.mark.parametrize("kind", KINDS)
def test_batch_update_equals_per_run_updates(kind):
    gains = {
        "pd": {"kp": [90.0, 95.0, 100.0]},
        "mpd": {"kD": [2.0, 2.4, 2.8]},
        "tdc": {"k1": [-0.01, -0.019, -0.03]},
        "tdc-fd": {"k2": [-20.0, -32.0, -40.0]},
    }
    name, values = next(iter(gains[kind].items()))
    batch = make(kind, **{name: values})
    batch.reset(3, [0.9e-3, 1e-3, 1.1e-3])
    singles = [make(kind, **{name: v}) for v in values]
    for s, y0 in zip(singles, [0.9e-3, 1e-3, 1.1e-3], strict=True):
        s.reset(1, y0)
    for k, y in enumerate(Y):
        ys = y + np.array([-1e-4, 0.0, 1e-4])
        out = batch.update(ys, [1.2e-3, 1.3e-3, 1.4e-3])
        one = [s.update(ys[j], 1.2e-3 + 1e-4 * j)[0] for j, s in enumerate(singles)]
        np.testing.assert_array_equal(out, one, err_msg=f"sample {k}")
    np.testing.assert_array_equal(batch.state, np.vstack([s.state for s in singles]))


@pytest.mark.parametrize("kind", ["tdc", "tdc-fd"])
def test_anti_windup_stores_the_limited_command(kind):
    c = make(kind, u_max=0.5, k1=-5.0)  # a fast integral action (still < a_m1) to wind up
    c.reset(1, 0.0)  # resting on the support, far below the command: the law winds up
    for _ in range(1000):
        u = c.update(0.0, 20e-3)[0]
        assert 0.0 <= u <= 0.5
        assert c.state[0, c.state_names.index("u_prev")] == u
    assert u == 0.5
    # Released, it leaves the limit at once instead of unwinding an accumulated excess.
    assert c.update(2.5e-3, 1e-3)[0] < 0.5


def test_pd_output_is_limited():
    c = make("pd", u_max=1.0)
    assert c.update(0.0, 0.5)[0] == 1.0
    assert c.update(0.5, 0.0)[0] == 0.0


bad = st.one_of(st.just(math.nan), st.just(math.inf), st.floats(max_value=0.0, allow_nan=False))


@settings(max_examples=30, deadline=None)
@given(value=bad, name=st.sampled_from(["kp", "derivative_bandwidth"]))
def test_bad_pd_gains_name_the_parameter(value, name):
    with pytest.raises(MaglevError, match=rf"^{name}"):
        make("pd", **{name: value})


@settings(max_examples=30, deadline=None)
@given(k1=st.floats(min_value=4.5**2, max_value=1e6), k2=st.floats(min_value=8.01, max_value=1e6))
def test_tdc_gains_that_destabilize_the_error_are_refused(k1, k2):
    with pytest.raises(MaglevError, match=r"^k1 must be < a_m1"):
        make("tdc", k1=k1)
    with pytest.raises(MaglevError, match=r"^k2 must be < a_m2"):
        make("tdc", k2=k2)


@settings(max_examples=30, deadline=None)
@given(gain=st.floats(max_value=-8.01, allow_nan=False, allow_infinity=False))
def test_unstable_observer_pole_is_refused(gain):
    with pytest.raises(MaglevError, match=r"^observer_gain must be > -a_m2"):
        make("tdc", observer_gain=gain)


def test_limits_batches_and_estimator_are_checked():
    with pytest.raises(MaglevError, match=r"^u_max must be > u_min"):
        make("pd", u_max=-1.0)
    with pytest.raises(MaglevError, match=r"^u_start must lie in"):
        make("tdc", u_start=9.0)
    with pytest.raises(MaglevError, match="same length n; kp has 2, kD has 3"):
        make("pd", kp=[1.0, 2.0], kD=[1.0, 2.0, 3.0])
    with pytest.raises(MaglevError, match=r"^kp\[1\] must be a finite number > 0"):
        make("pd", kp=[1.0, -2.0])
    with pytest.raises(MaglevError, match=r"^estimator must be one of"):
        TDC(TS, **TDC_ARGS, estimator="magic")
    with pytest.raises(MaglevError, match="n must match"):
        make("pd", kp=[1.0, 2.0]).reset(3)
