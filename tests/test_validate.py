"""The shared input checks name the parameter, the value and what is allowed."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from maglevkit import validate
from maglevkit.errors import MaglevError


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_positive_accepts_exactly_the_finite_positive_numbers(x):
    if math.isfinite(x) and x > 0:
        assert validate.positive("height", x) == x
    else:
        with pytest.raises(MaglevError, match=r"^height must be a finite number > 0; got"):
            validate.positive("height", x)


def test_points_shape_and_finiteness():
    arr, single = validate.points("points", [0.0, 0.0, 1.0])
    assert single and arr.shape == (1, 3)
    with pytest.raises(MaglevError, match=r"points must have shape \(N, 3\); got shape \(4, 2\)"):
        validate.points("points", np.zeros((4, 2)))
    with pytest.raises(MaglevError, match="points must hold finite numbers only"):
        validate.points("points", [[0.0, np.nan, 0.0]])


def test_integer_and_choices():
    assert validate.integer("layers", 12.0, minimum=1) == 12
    with pytest.raises(MaglevError, match="layers must be a whole number >= 1; got 0"):
        validate.integer("layers", 0, minimum=1)
    with pytest.raises(MaglevError, match="layers must be a whole number"):
        validate.integer("layers", 2.5)
    with pytest.raises(MaglevError, match="mode must be one of 'voltage', 'current'; got 'x'"):
        validate.one_of("mode", "x", ("voltage", "current"))
