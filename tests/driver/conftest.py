"""Fixtures of the driver tests: a fake UR controller in its own process."""

import pytest
from driver_helpers import start_fake


@pytest.fixture
def fake(spawn):
    return start_fake(spawn)
