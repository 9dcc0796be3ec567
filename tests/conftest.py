"""Fixtures shared by the tests of the in-house model against JSBSim."""

import pytest

from wind_factory.jsbsim.fdmexec import open_fdm
from wind_factory.model.airframe import load_airframe


@pytest.fixture(scope="module")
def airframe():
    """Maraal's parameters as the in-house model reads them (paper-equivalent level)."""
    return load_airframe("maraal")


@pytest.fixture(scope="module")
def fdm():
    """A quiet JSBSim flying Maraal at the paper-equivalent level."""
    return open_fdm("maraal_paper")
