"""Gymnasium face of the arenas: ``gym.make("urf/Corridor-v0")`` and friends."""

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.arena.figures import arena_figure, plt
from pipeline.arena.layout import Layout


def observation_space(batch: ArenaBatch) -> spaces.Box:
    """The ``Box`` of one copy's observation: distances from 0, the bearing in [-pi, pi].

    ``light_dist`` is bounded by the boundary's diagonal plus 1 m (a robot just outside it).
    """
    robot, (xmin, ymin, xmax, ymax) = batch.robot, batch.layout.boundary
    diag, n = float(np.hypot(xmax - xmin, ymax - ymin)), robot.n_sensors
    low = np.array([0.0, -np.pi] + [0.0] * n, dtype=np.float32)
    high = np.array([diag + 1.0, np.pi] + [robot.sensor_range] * n, dtype=np.float32)
    return spaces.Box(low, high, dtype=np.float32)


def frame(batch: ArenaBatch, copy: int, obs: np.ndarray) -> np.ndarray:
    """Copy ``copy`` of ``batch``: its arena, robot and rays (readings ``obs[2:]``) as RGB.

    Returns:
        An (H, W, 3) uint8 array.

    """
    fig = arena_figure(
        batch.layout, batch.rf.k_min, batch.pose[copy], batch.robot.radius,
        batch.robot.sensor_angles, obs[2:],
    )  # fmt: skip
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return image


class ArenaEnv(gym.Env):
    """A round robot that must reach the light, under the universal reward function.

    ## Action space
    ``Discrete(3)``: 0 = forward, 1 = forward-left, 2 = forward-right. Every action turns
    by its angle (0, +0.4, -0.4 rad by default) and then moves 5 cm forward; a move that
    would overlap an obstacle or wall is refused (the robot turns in place).

    ## Observation space
    ``Box(float32, (11,))``: ``[light_dist, light_angle, prox_0 ... prox_8]``. ``light_dist``
    is the distance (m) from the robot centre to the light; ``light_angle`` in (-pi, pi] the
    light's bearing relative to the heading, positive to the left (ccw); ``prox_i`` the
    distance (m) from the robot's surface to the first obstacle along sensor ray ``i`` at
    angle ``sensor_angles[i]``, ``sensor_range`` when nothing is hit within range.

    ## Rewards (eq. 1 of the paper, nothing else)
    +100 when ``light_dist <= k_min``; -1 when ``light_dist >= k_max`` or when the robot
    leaves the arena boundary; 0 otherwise. ``light_dist`` is compared as observed (float32).

    ## Episode end
    Terminated at the light or outside the boundary; truncated after ``max_steps`` ticks.
    Once an episode has ended, :meth:`step` raises ``gymnasium.error.ResetNeeded`` (and
    leaves the robot where it is) until :meth:`reset`.

    ## Reset
    ``reset(seed=..., options={"pose": (x, y, yaw)})`` places the robot exactly there
    (a pose overlapping an obstacle or outside the boundary is refused); without a pose a
    start is drawn uniformly from the layout's start region with ``self.np_random``.

    ## Rendering
    ``render_mode="rgb_array"``: :meth:`render` returns the arena with the robot and its
    proximity rays (Fig. 1 of the report) as an RGB array.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, arena: str = "open", render_mode: str | None = None, **overrides: Any):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._batch = make_arena_batch(arena, copies=1, **overrides)
        self._obs = np.zeros(2 + self._batch.robot.n_sensors, dtype=np.float32)
        self.observation_space = observation_space(self._batch)
        self.action_space = spaces.Discrete(self._batch.robot.n_actions)
        self._ended = False  # the episode terminated or was truncated: reset() first

    @property
    def layout(self) -> Layout:
        """The parsed arena layout."""
        return self._batch.layout

    @property
    def sensor_angles(self) -> np.ndarray:
        """Angles (radians, ccw positive, relative to the heading) of the proximity rays."""
        return np.asarray(self._batch.robot.sensor_angles)

    @property
    def sensor_range(self) -> float:
        """Range of the proximity sensors beyond the robot's surface (m)."""
        return self._batch.robot.sensor_range

    @property
    def robot_radius(self) -> float:
        """Radius of the round robot (m)."""
        return self._batch.robot.radius

    @property
    def pose(self) -> tuple[float, float, float]:
        """Current ``(x, y, yaw)``; yaw 0 faces +x."""
        x, y, yaw = self._batch.pose[0]
        return float(x), float(y), float(yaw)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode at ``options["pose"]`` or at a random start."""
        super().reset(seed=seed)
        if options and options.get("pose") is not None:
            pose = np.asarray(options["pose"], dtype=np.float64).reshape(1, 3)
            self._batch.check_poses(np.array([0]), pose)
        else:
            pose = self._batch.sample_starts(self.np_random, 1)
        self._obs = self._batch.reset(np.array([0]), pose)[0].copy()
        self._ended = False
        return self._obs.copy(), {}

    def step(self, action: int):
        """Move the robot by ``action``; returns ``(obs, reward, terminated, truncated, info)``."""
        if not self.action_space.contains(action):
            raise ValueError(f"action must be one of 0..{self.action_space.n - 1}, got {action!r}")
        if self._ended:
            raise gym.error.ResetNeeded(
                "step() after the episode ended (terminated or truncated): call reset() first"
            )
        out = self._batch.step(np.array([int(action)]))
        self._ended = bool(out.terminated[0] or out.truncated[0])
        info = {"reached_light": bool(out.reached[0]), "blocked": bool(out.blocked[0])}
        self._obs = out.obs[0].copy()
        return (
            self._obs.copy(),
            float(out.reward[0]),
            bool(out.terminated[0]),
            bool(out.truncated[0]),
            info,
        )

    def render(self) -> np.ndarray | None:
        """The arena, the robot and its rays as an (H, W, 3) uint8 array (``rgb_array``)."""
        if self.render_mode is None:
            return None
        return frame(self._batch, 0, self._obs)

    def close(self) -> None:
        """Release the PyBullet client."""
        self._batch.close()
