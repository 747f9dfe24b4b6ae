"""Fixtures of the control tests."""

import pytest
from control_helpers import I0, TS, U_MAX, Z0, A, B

from maglevkit.control.design import design


@pytest.fixture(scope="session")
def paper_design():
    """The default design at the paper's linearization (z0 = 1 mm, Ts = 1 ms)."""
    return design(Z0, I0, A, B, TS, U_MAX)
