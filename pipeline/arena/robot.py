"""The round robot: size, discrete actions and sensor geometry (``conf/robot/*.yaml``)."""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.arena.layout import LayoutError


@dataclass(frozen=True)
class RobotSpec:
    """A round robot with ``len(turns)`` actions: turn by ``turns[a]``, then move ``step``."""

    radius: float
    step: float
    action_names: tuple[str, ...]
    turns: tuple[float, ...]
    sensor_angles: tuple[float, ...]
    sensor_range: float

    def __post_init__(self) -> None:
        for key in ("radius", "step", "sensor_range"):
            if getattr(self, key) <= 0:
                raise LayoutError(f"robot.{key} must be > 0, got {getattr(self, key)}")
        if self.step >= self.radius:
            raise LayoutError(
                f"robot.step ({self.step}) must be smaller than robot.radius "
                f"({self.radius}) so that no move can jump through a wall"
            )
        if not self.turns:
            raise LayoutError("robot.actions must list at least one action")

    @property
    def n_actions(self) -> int:
        """Number of discrete actions."""
        return len(self.turns)

    @property
    def n_sensors(self) -> int:
        """Number of proximity rays."""
        return len(self.sensor_angles)

    @classmethod
    def from_dict(cls, spec: Mapping[str, Any]) -> "RobotSpec":
        """Build from one ``conf/robot`` file (a mapping)."""
        actions = list(spec["actions"])
        return cls(
            radius=float(spec["radius"]),
            step=float(spec["step"]),
            action_names=tuple(str(a["name"]) for a in actions),
            turns=tuple(float(a["turn"]) for a in actions),
            sensor_angles=tuple(float(x) for x in spec["sensor_angles"]),
            sensor_range=float(spec["sensor_range"]),
        )


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Wrap angles (radians) into (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle), 2 * np.pi)


def light_sensor(pose: np.ndarray, light: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Distance and bearing (ccw positive, relative to heading) of the light, per pose (K, 3)."""
    dx = light[0] - pose[:, 0]
    dy = light[1] - pose[:, 1]
    return np.hypot(dx, dy), wrap_angle(np.arctan2(dy, dx) - pose[:, 2])


def propose_moves(pose: np.ndarray, actions: np.ndarray, robot: RobotSpec) -> np.ndarray:
    """Poses (K, 3) after turning by each action's angle and moving one step forward."""
    yaw = wrap_angle(pose[:, 2] + np.asarray(robot.turns)[actions])
    x = pose[:, 0] + robot.step * np.cos(yaw)
    y = pose[:, 1] + robot.step * np.sin(yaw)
    return np.stack([x, y, yaw], axis=-1)
