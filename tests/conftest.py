import numpy as np
import pytest

from aircdpr.cable import cable_env
from aircdpr.params import load_params


@pytest.fixture(scope="session", autouse=True)
def _private_cache(tmp_path_factory):
    """Tests never write the user's cache (~/.cache/aircdpr)."""
    mp = pytest.MonkeyPatch()
    mp.setenv("AIRCDPR_CACHE_DIR", str(tmp_path_factory.mktemp("aircdpr-cache")))
    yield
    mp.undo()


@pytest.fixture(scope="session")
def paper():
    return load_params("paper")


@pytest.fixture(scope="session")
def cable_test():
    return load_params("paper-cable-test")


@pytest.fixture(scope="session")
def env(paper):
    return cable_env(paper)


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: end-to-end tests of more than a few seconds")
