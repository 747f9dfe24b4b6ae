"""Shared rigs and designed controllers of the real-time loop tests (designed once)."""

import pytest

from maglevkit.control.design import default_controllers
from maglevkit.plant import Rig


@pytest.fixture(scope="session")
def ideal_rig():
    """The ideal rig: ideal sensor and converters, current source, no noise."""
    return Rig.ideal()


@pytest.fixture(scope="session")
def ideal_pd(ideal_rig):
    """The designed PD of the ideal rig."""
    return default_controllers(ideal_rig)["pd"]
