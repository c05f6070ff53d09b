"""Gymnasium ids of the shipped arenas, registered lazily on ``import pipeline``."""

import gymnasium as gym

from pipeline.core.config import load_group

#: Gymnasium id -> arena layout name (a YAML file under ``conf/arena/``).
ENV_IDS: dict[str, str] = {
    "urf/Obstacles-v0": "obstacles",
    "urf/WallHole-v0": "wall_hole",
    "urf/Corridor-v0": "corridor",
    "urf/Open-v0": "open",
}


def register_envs() -> None:
    """Register every shipped arena with Gymnasium (idempotent).

    ``spec.max_episode_steps`` is the universal RF's time limit (``conf/rf/universal.yaml``),
    where the env truncates itself; an ``rf`` override of ``max_steps`` needs a matching
    ``gym.make(..., max_episode_steps=...)``.
    """
    max_steps = int(load_group("rf", "universal")["max_steps"])
    for env_id, arena in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="pipeline.arena.gym_env:ArenaEnv",
                kwargs={"arena": arena},
                max_episode_steps=max_steps,
            )
