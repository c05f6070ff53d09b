"""urf-pipeline: one universal reward function, many arenas, extracted skill RFs.

Importing the package registers a Gymnasium id for every arena of ``conf/arena/``
(``urf/Obstacles-v0``, ``urf/WallHole-v0``, ``urf/Corridor-v0``, ``urf/Open-v0``, ...) and
``urf/Family-v0`` for the arena families, lazily: PyBullet is only imported when an env is
made.
"""

from pipeline.arena.registration import register_envs
from pipeline.design.registration import register_family_env

register_envs()
register_family_env()

__all__ = ["register_envs", "register_family_env"]
