import numpy as np
import pytest

from pipeline.rewards.universal import UniversalRF, episode_outcome, universal_rf


def test_universal_rf_is_eq1():
    d = np.array([0.0, 0.2, 0.2001, 3.0, 5.999, 6.0, 7.5])
    assert universal_rf(d, k_min=0.2, k_max=6.0).tolist() == [100, 100, 0, 0, 0, -1, -1]


def test_universal_rf_keeps_shape():
    assert universal_rf(np.zeros((2, 3)), 0.2, 6.0).shape == (2, 3)


@pytest.mark.parametrize(("k_min", "k_max"), [(0.5, 0.5), (1.0, 0.5), (0.0, 1.0)])
def test_rf_refuses_bad_thresholds(k_min, k_max):
    with pytest.raises(ValueError, match="k_min < k_max"):
        UniversalRF(k_min, k_max, 500)


def test_leaving_the_boundary_pays_the_too_far_reward_and_terminates():
    rf = UniversalRF(0.2, 6.0, 500)
    reward, terminated, reached = episode_outcome(
        np.array([0.1, 2.0, 2.0, 6.5]), np.array([False, False, True, False]), rf
    )
    assert reward.tolist() == [100, 0, -1, -1]
    assert terminated.tolist() == [True, False, True, True]
    assert reached.tolist() == [True, False, False, False]
