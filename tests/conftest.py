"""Fixtures shared by the tests; helpers live in ``support.py``."""

import numpy as np
import pytest

import pipeline  # noqa: F401  (registers the Gymnasium ids)

#: The module whose ``dvc repro`` of the smoke study runs in the background (SmokeStudy).
DVC_STUDY = "test_dvc_study.py"


def pytest_collection_modifyitems(items):
    """The DVC study's tests run last: its repro started with the session (``smoke_study``)."""
    late = [item for item in items if item.path.name == DVC_STUDY]
    items[:] = [item for item in items if item.path.name != DVC_STUDY] + late


@pytest.fixture(scope="session", autouse=True)
def smoke_study(request, tmp_path_factory):
    """tests/test_dvc_study.py's smoke study, its ``dvc repro`` under way from the first test.

    None when none of that module's tests is selected.
    """
    if not any(item.path.name == DVC_STUDY for item in request.session.items):
        yield None
        return
    from test_dvc_study import SmokeStudy

    study = SmokeStudy(tmp_path_factory.mktemp("study"))
    try:
        yield study
    finally:
        study.stop()


@pytest.fixture
def rng():
    return np.random.default_rng(0)
