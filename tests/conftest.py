import numpy as np
import pytest

from aircdpr.cable import cable_env
from aircdpr.params import load_params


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
