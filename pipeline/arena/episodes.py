"""Episodes over the batched core: starts, the universal RF, termination, time limit.

:class:`ArenaBatch` is the one episodic simulator; the Gymnasium env (K=1), the tabular
trainer and the evaluator all drive it.
"""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.arena.core import BatchedArena
from pipeline.arena.layout import Layout, LayoutError, load_layout, validate_layout
from pipeline.arena.robot import RobotSpec
from pipeline.core.config import load_group
from pipeline.rewards.universal import UniversalRF, episode_outcome


@dataclass(frozen=True)
class Step:
    """What one tick returns, per copy (arrays of length K)."""

    obs: np.ndarray  # (K, 11) float32: the observation reached (before any reset)
    reward: np.ndarray  # float64
    terminated: np.ndarray  # light reached or boundary left
    truncated: np.ndarray  # time limit hit (and not terminated)
    reached: np.ndarray  # light reached (success)
    blocked: np.ndarray  # the move was refused by a collision


class ArenaBatch:
    """K episodic copies of one arena (see :class:`~pipeline.arena.core.BatchedArena`)."""

    def __init__(
        self, layout: Layout, robot: RobotSpec, rf: UniversalRF, copies: int, num_threads: int = 0
    ):
        validate_layout(layout, robot.radius, rf.k_min)
        self.layout, self.robot, self.rf = layout, robot, rf
        self.core = BatchedArena(layout, robot, copies, num_threads=num_threads)
        self.copies = copies
        self.t = np.zeros(copies, dtype=np.int64)
        self.obs = np.zeros((copies, 2 + robot.n_sensors), dtype=np.float32)

    @property
    def pose(self) -> np.ndarray:
        """(K, 3) current poses ``(x, y, yaw)``."""
        return self.core.pose

    def sample_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` start poses drawn uniformly from the start region (always collision-free)."""
        return self.layout.start.sample(rng, n)

    def check_poses(self, idx: np.ndarray, pose: np.ndarray) -> None:
        """Refuse poses outside the boundary or overlapping an obstacle (LayoutError)."""
        pose = np.asarray(pose, dtype=np.float64).reshape(-1, 3)
        if not np.all(np.isfinite(pose)):
            bad = pose[np.argmax(~np.all(np.isfinite(pose), axis=1))]
            raise LayoutError(f"arena {self.layout.name}: pose {tuple(bad)} is not finite")
        outside = ~self.layout.inside(pose[:, :2])
        overlap = self.core.overlapping(np.asarray(idx), pose)
        for bad, why in (
            (outside, "lies outside the boundary"),
            (overlap, "overlaps an obstacle or wall"),
        ):
            if bad.any():
                x, y, yaw = pose[np.argmax(bad)]
                raise LayoutError(
                    f"arena {self.layout.name}: pose ({x:.3f}, {y:.3f}, {yaw:.3f}) {why}"
                )

    def reset(self, idx: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """Start new episodes in copies ``idx`` at ``pose`` (n, 3); returns all K observations."""
        self.core.place(idx, pose)
        self.t[idx] = 0
        self.obs[idx] = self.core.observe(idx)[0]
        return self.obs

    def step(self, actions: np.ndarray) -> Step:
        """One tick of every copy. Finished copies must be reset before the next tick."""
        blocked = self.core.step(actions)
        self.t += 1
        obs, inside = self.core.observe()
        reward, terminated, reached = episode_outcome(obs[:, 0], ~inside, self.rf)
        truncated = (self.t >= self.rf.max_steps) & ~terminated
        self.obs = obs.copy()
        return Step(obs, reward, terminated, truncated, reached, blocked)

    def close(self) -> None:
        """Release the PyBullet client."""
        self.core.close()


def make_arena_batch(
    arena: str | Mapping[str, Any],
    copies: int | None = None,
    robot: Mapping[str, Any] | None = None,
    rf: Mapping[str, Any] | None = None,
    num_threads: int = 0,
) -> ArenaBatch:
    """Build an :class:`ArenaBatch` from config mappings (defaults: ``conf/`` files).

    Args:
        arena: an arena name (``conf/arena/<name>.yaml``) or its mapping.
        copies: K; default ``arena.copies``.
        robot: a ``conf/robot`` mapping; default ``conf/robot/default.yaml``.
        rf: a ``conf/rf`` mapping; default ``conf/rf/universal.yaml``.
        num_threads: threads of PyBullet's ray batch (0: all cores, 1: this one).

    """
    spec = load_group("arena", arena) if isinstance(arena, str) else arena
    robot_spec = RobotSpec.from_dict(robot or load_group("robot", "default"))
    rf_spec = dict(rf or load_group("rf", "universal"))
    universal = UniversalRF(
        float(rf_spec["k_min"]), float(rf_spec["k_max"]), int(rf_spec["max_steps"])
    )
    k = int(copies if copies is not None else spec.get("copies", 1))
    return ArenaBatch(load_layout(spec), robot_spec, universal, k, num_threads=num_threads)
