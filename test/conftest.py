"""Shared fixtures: the thesis parameters and a seeded random generator."""
import os

import numpy as np
import pytest

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")


@pytest.fixture
def params():
    from dd2lm_sim.params import load_params
    return load_params()


@pytest.fixture
def rng():
    return np.random.default_rng(19930101)
