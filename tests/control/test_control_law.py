"""Each control law is one declaration: what the controller classes take from it."""

import inspect
import re

import numpy as np
import pytest
from control_helpers import PD_ARGS, TDC_ARGS, TS

from maglevkit.control import PD, TDC, ModelFollowingPD
from maglevkit.control.alternatives import full_design
from maglevkit.control.law import Law, Param
from maglevkit.control.laws import LAWS
from maglevkit.errors import MaglevError
from maglevkit.layout import Layout
from maglevkit.plant import Rig


@pytest.mark.parametrize("cls", [PD, ModelFollowingPD, TDC])
def test_the_class_attributes_come_from_the_declaration(cls):
    law = cls.law
    assert cls.state_names == law.state.names
    assert cls.limit_columns == (law.packed["u_min"].index, law.packed["u_max"].index)
    if law.reference is None:
        assert cls.reference_slots == ()
    else:
        assert cls.reference_slots == (law.state["x_m"].index, law.state["v_m"].index)
    signature = inspect.signature(cls)
    assert list(signature.parameters) == ["sample_time", *(p.name for p in law.params)]
    for p in law.params:
        assert f"    {p.name} : " in cls.__doc__  # the docstring's parameter list
    assert LAWS[law.name] is cls


def test_packed_values_land_in_their_named_slots():
    tdc = TDC(TS, **TDC_ARGS, estimator="observer-rate")
    p = tdc.params[0]
    ix = TDC.law.packed.index
    assert p[ix.k1] == TDC_ARGS["k1"] and p[ix.b_bar] == TDC_ARGS["b_bar"]
    assert p[ix.estimator] == 2.0 and p[ix.inv_ts] == 1.0 / TS
    assert p[ix.alpha] == pytest.approx(np.exp(-TDC_ARGS["filter_bandwidth"] * TS))
    assert p[ix.a_m1] == pytest.approx(4.5**2) and p[ix.a_m2] == pytest.approx(2 * 0.89 * 4.5)
    # The observer puts its error pole at exp(-(a_m2 + K) Ts) (observers.py).
    assert p[ix.lam] == pytest.approx(np.exp(-(2 * 0.89 * 4.5 + TDC_ARGS["observer_gain"]) * TS))
    tdc.reset(1, 1e-3)
    s = tdc.state[0]
    assert s[TDC.law.state.index.u_prev] == TDC_ARGS["u_start"]
    assert s[TDC.law.state.index.x_m] == 1e-3 and s[TDC.law.state.index.v_m] == 0.0
    assert tdc.name == "tdc-obs-rate"
    assert tdc.parameters()["estimator"] == "observer-rate"


def test_names_and_values_are_checked_from_the_declaration():
    with pytest.raises(MaglevError, match=r"^kd is not a parameter of the pd law; allowed: i0"):
        PD(TS, **{**PD_ARGS, "kd": 2.0})
    args = dict(PD_ARGS)
    del args["kp"]
    with pytest.raises(MaglevError, match=r"^kp is missing"):
        PD(TS, **args)
    with pytest.raises(MaglevError, match=r"^kD must be a finite number >= 0"):
        PD(TS, **{**PD_ARGS, "kD": -1.0})
    with pytest.raises(MaglevError, match=r"^zeta\[1\] must be a finite number > 0"):
        ModelFollowingPD(TS, **PD_ARGS, zeta=[0.9, 0.0])
    with pytest.raises(MaglevError, match=r"^u_max must be a number > -inf"):
        PD(TS, **{**PD_ARGS, "u_max": float("nan")})
    assert PD(TS, **{**PD_ARGS, "u_max": float("inf")}).params[0, PD.limit_columns[1]] == np.inf


def test_repr_names_the_law_and_its_main_gains():
    assert repr(PD(TS, **PD_ARGS)) == (
        "PD(i0=0.3 A, kp=95 A/m, kD=2.4 A s/m, sample_time=0.001 s)"
    )
    fd = TDC(TS, **TDC_ARGS, estimator="difference")
    assert repr(fd).startswith("TDC('tdc-fd', k1=-0.019 1/s^2, k2=-0.0011 1/s, b_bar=32.25")
    batch = PD(TS, **{**PD_ARGS, "kp": [90.0, 95.0]})
    assert "kp=[90, 95] A/m" in repr(batch)
    with pytest.raises(MaglevError, match="one parameter set"):
        batch.parameters()


def test_every_designed_controller_names_its_law_and_main_gains():
    """Each law's repr, read back: its class, its name when it differs from the law's, and
    each main parameter's value (to 4 digits) and declared unit."""
    for name, loop in full_design(Rig.paper()).loops.items():
        c, law = loop.controller, type(loop.controller).law
        text = repr(c)
        assert text.startswith(type(c).__name__ + "("), text
        assert (repr(name) in text) == (name != law.name), text
        mains = [p for p in law.params if p.main]
        assert mains, name
        for p in mains:
            shown = re.search(rf"\b{p.name}=(.+?), \w+=", text).group(1)
            if p.is_choice:
                assert shown == repr(c.values[p.name]), text
                continue
            number, _, unit = shown.partition(" ")
            assert float(number) == pytest.approx(c.values[p.name][0], rel=5e-4), text
            assert unit == p.unit, text


def test_a_bad_declaration_fails_when_it_is_made():
    packed = Layout("x", [("u_min", "A", ""), ("u_max", "A", "")])
    state = Layout("x_state", [("y_prev", "m", "")])
    good = dict(name="x", title="t", params=(Param("u_max", "A", ("finite",), "d"),),
                packed=packed, state=state, init={"y_prev": "y0"}, derive=lambda v, ts: {})
    Law(**good)
    with pytest.raises(ValueError, match="start value"):
        Law(**{**good, "init": {}})
    with pytest.raises(ValueError, match="unknown 'u_start'"):
        Law(**{**good, "init": {"y_prev": "u_start"}})
    with pytest.raises(ValueError, match="reference slot"):
        Law(**{**good, "reference": ("x_m", "v_m")})
    with pytest.raises(ValueError, match="unit"):
        Law(**{**good, "params": (Param("u_max", "furlong", ("finite",), "d"),)})
