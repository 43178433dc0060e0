"""Shared fixtures of the Python tests, and the hypothesis profile (see profiles.py)."""

from __future__ import annotations

import numpy as np
import pytest

import hexapod
import profiles
from paper import JOINT_CODES

# Before any test module is imported: their @settings decorators take their defaults, and
# their budgets (profiles.examples), from the loaded profile.
profiles.load()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20031)


@pytest.fixture(scope="session")
def ss() -> hexapod.Machine:
    return hexapod.Machine.ingersoll()


@pytest.fixture(scope="session", params=JOINT_CODES)
def machine(request: pytest.FixtureRequest) -> hexapod.Machine:
    return hexapod.Machine.ingersoll(request.param)
