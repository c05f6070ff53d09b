"""Fixtures shared by the tests; helpers live in ``support.py``."""

import numpy as np
import pytest

import pipeline  # noqa: F401  (registers the Gymnasium ids)


@pytest.fixture
def rng():
    return np.random.default_rng(0)
