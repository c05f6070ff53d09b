"""Gymnasium ids of the arenas, registered lazily on ``import pipeline``.

Every layout file ``conf/arena/<name>.yaml`` is ``urf/<Name>-v0``, its name in CamelCase
(``wall_hole`` is ``urf/WallHole-v0``, ``sample-obstacles-3`` is
``urf/SampleObstacles3-v0``). Each id makes an :class:`~pipeline.arena.gym_env.ArenaEnv`
with ``gym.make`` and an :class:`~pipeline.arena.vector_env.ArenaVectorEnv` with
``gym.make_vec(..., vectorization_mode="vector_entry_point")``. Registering reads the
names of the files, not the files: nothing is built or imported until an env is made.
"""

import re
from collections.abc import Mapping
from functools import cache
from typing import Any

import gymnasium as gym

from pipeline.core.config import known_options, load_group


def env_id(name: str) -> str:
    """The Gymnasium id of an arena or family name: ``urf/`` + CamelCase + ``-v0``."""
    return f"urf/{''.join(part.capitalize() for part in re.split(r'[-_]', name))}-v0"


def arena_ids() -> dict[str, str]:
    """Gymnasium id -> arena name, one for each ``conf/arena/*.yaml`` file.

    Raises:
        ValueError: when two file names give one id (``a_b`` and ``a-b``); rename one.

    """
    ids: dict[str, str] = {}
    for name in known_options("arena"):
        if ids.setdefault(env_id(name), name) != name:
            raise ValueError(
                f"conf/arena/{name}.yaml and {ids[env_id(name)]}.yaml both give the id "
                f"{env_id(name)}: rename one of them"
            )
    return ids


@cache
def time_limit() -> int:
    """``max_steps`` of ``conf/rf/universal.yaml``: every id's ``max_episode_steps``."""
    return int(load_group("rf", "universal")["max_steps"])


def register_env(
    env_id: str, entry_point: str, vector_entry_point: str, kwargs: Mapping[str, Any]
) -> None:
    """Register one id (idempotent), truncated at the universal RF's time limit.

    ``spec.max_episode_steps`` is ``max_steps`` of ``conf/rf/universal.yaml``, where the env
    truncates itself; an ``rf`` override of ``max_steps`` needs a matching
    ``gym.make(..., max_episode_steps=...)``.
    """
    if env_id not in gym.registry:
        gym.register(
            id=env_id,
            entry_point=entry_point,
            vector_entry_point=vector_entry_point,
            kwargs=dict(kwargs),
            max_episode_steps=time_limit(),
        )


def register_envs() -> None:
    """Register every arena of ``conf/arena/`` with Gymnasium (idempotent)."""
    for arena_env_id, arena in arena_ids().items():
        register_env(
            arena_env_id,
            "pipeline.arena.gym_env:ArenaEnv",
            "pipeline.arena.vector_env:ArenaVectorEnv",
            {"arena": arena},
        )
