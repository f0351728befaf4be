"""Shared fixtures."""

import pytest

from falling_risk import paper_model


@pytest.fixture(scope="session")
def model():
    return paper_model()
