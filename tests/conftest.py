"""Shared fixtures of the Python tests."""

from __future__ import annotations

import numpy as np
import pytest

import hexapod
from paper import JOINT_CODES


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20031)


@pytest.fixture(scope="session")
def ss() -> hexapod.Machine:
    return hexapod.Machine.ingersoll()


@pytest.fixture(scope="session", params=JOINT_CODES)
def machine(request: pytest.FixtureRequest) -> hexapod.Machine:
    return hexapod.Machine.ingersoll(request.param)
