"""urf-pipeline: one universal reward function, many arenas, extracted skill RFs.

Importing the package registers the Gymnasium ids ``urf/Obstacles-v0``,
``urf/WallHole-v0``, ``urf/Corridor-v0`` and ``urf/Open-v0`` (lazily: PyBullet is only
imported when an env is made).
"""

from pipeline.arena.registration import register_envs

register_envs()

__all__ = ["register_envs"]
