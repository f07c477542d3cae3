"""Shared fixtures (the thesis parameters, their arm model, a seeded random generator) and the test groups.

Tests under ``test/unit/`` run in one process in milliseconds to seconds; those under
``test/integration/`` start ROS 2 nodes as processes and carry the ``integration`` marker
(``pytest -m "not integration"`` runs the unit tests alone).
"""
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (CI must not be flaky);
# DD2LM_HYPOTHESIS=explore draws fresh ones to hunt for new failures.
settings.register_profile("repeatable", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("explore", deadline=None, print_blob=True)
settings.load_profile("explore" if os.environ.get("DD2LM_HYPOTHESIS") == "explore" else "repeatable")

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")


@pytest.fixture
def params():
    from dd2lm_sim.params import load_params
    return load_params()


@pytest.fixture
def model(params):
    """The arm model of the thesis parameters on the default (bond-graph) backend, built once
    per test and passed to what needs it."""
    from dd2lm_sim.arm_model import build_arm_model
    return build_arm_model(params)


@pytest.fixture
def rng():
    return np.random.default_rng(19930101)


INTEGRATION = Path(__file__).resolve().parent / "integration"


def pytest_collection_modifyitems(items):
    for item in items:
        if INTEGRATION in Path(item.fspath).parents:
            item.add_marker(pytest.mark.integration)
