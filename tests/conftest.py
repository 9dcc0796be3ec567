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


@pytest.fixture(scope="session", autouse=True)
def _own_cache_dir(tmp_path_factory):
    """The suite remembers JSBSim load checks (`wind_factory.factory.loadcache`) in a folder
    of its own, not in the user's ~/.cache (subprocesses the tests start inherit it)."""
    import os
    old = os.environ.get("XDG_CACHE_HOME")
    os.environ["XDG_CACHE_HOME"] = str(tmp_path_factory.mktemp("xdg-cache"))
    yield
    if old is None:
        os.environ.pop("XDG_CACHE_HOME", None)
    else:
        os.environ["XDG_CACHE_HOME"] = old
