"""The universal reinforcement function (eq. 1 of the paper) and episode outcomes."""

from dataclasses import dataclass

import numpy as np

REWARD_LIGHT = 100.0
REWARD_FAR = -1.0


@dataclass(frozen=True)
class UniversalRF:
    """Parameters of eq. 1 and the task's time limit (``conf/rf/universal.yaml``)."""

    k_min: float
    k_max: float
    max_steps: int

    def __post_init__(self) -> None:
        if not 0.0 < self.k_min < self.k_max:
            raise ValueError(
                f"universal RF needs 0 < k_min < k_max, got k_min={self.k_min}, k_max={self.k_max}"
            )
        if self.max_steps < 1:
            raise ValueError(f"universal RF max_steps must be >= 1, got {self.max_steps}")


def universal_rf(light_dist: np.ndarray, k_min: float, k_max: float) -> np.ndarray:
    """Eq. 1: +100 where ``light_dist <= k_min``, -1 where ``light_dist >= k_max``, else 0.

    The one evaluation of eq. 1: :func:`episode_outcome` reads termination and success from
    its reward. Both comparisons are made in float32, the precision of the observation
    (``obs[0]``): a float64 distance is first rounded to float32, as the observation rounds
    it, and so are ``k_min`` and ``k_max``. A state's reward is thus a function of what the
    robot observes, and a distance of exactly ``k_min`` (in float64 or float32) pays +100.

    Args:
        light_dist: distances (metres) from robot centre to the light, any shape.
        k_min: the "light reached" threshold.
        k_max: the "too far" threshold.

    Returns:
        float64 rewards of the same shape.

    """
    d = np.asarray(light_dist, dtype=np.float32)
    at_light, too_far = d <= np.float32(k_min), d >= np.float32(k_max)
    return np.where(at_light, REWARD_LIGHT, np.where(too_far, REWARD_FAR, 0.0))


def episode_outcome(
    light_dist: np.ndarray, outside: np.ndarray, rf: UniversalRF
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reward, termination and success of the states reached after a tick.

    Leaving the boundary counts as "too far" (-1). Nothing else is rewarded. An episode
    ends exactly where the reward is not 0: at the light (+100, success) or out of range
    (-1), as :func:`universal_rf` decides it, so reward and termination always agree.

    Returns:
        ``(reward, terminated, reached_light)`` arrays of the shape of ``light_dist``.

    """
    reward = np.where(outside, REWARD_FAR, universal_rf(light_dist, rf.k_min, rf.k_max))
    return reward, reward != 0.0, reward == REWARD_LIGHT
