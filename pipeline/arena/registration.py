"""Gymnasium ids of the shipped arenas, registered lazily on ``import pipeline``."""

import gymnasium as gym

#: Gymnasium id -> arena layout name (a YAML file under ``conf/arena/``).
ENV_IDS: dict[str, str] = {
    "urf/Obstacles-v0": "obstacles",
    "urf/WallHole-v0": "wall_hole",
    "urf/Corridor-v0": "corridor",
    "urf/Open-v0": "open",
}


def register_envs() -> None:
    """Register every shipped arena with Gymnasium (idempotent)."""
    for env_id, arena in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="pipeline.arena.gym_env:ArenaEnv",
                kwargs={"arena": arena},
            )
