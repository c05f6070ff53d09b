"""The arena families as Gymnasium envs: ``gym.make("urf/Family-v0", family=..., seed=...)``.

The id's kwargs are the family's named parameters and a seed; the env's layout is
:func:`~pipeline.design.family.sample_layout` of them, the layout
``python -m pipeline.design.family sample <family> seed=<seed> <key>=<value> ...`` prints
and writes (``tests/test_family_env.py``). A search or a curriculum outside the project
draws layouts through it::

    env = gym.make("urf/Family-v0", family="obstacles", seed=3, count=6)
    envs = gym.make_vec("urf/Family-v0", num_envs=64, vectorization_mode="vector_entry_point",
                        family="wall_hole", seed=0, hole_width=0.8)

An unknown family or parameter, or a value outside its range, is refused with the one-line
``ValueError`` of :func:`~pipeline.design.family.resolve_params`; a layout with no path
from a start to the light with a :class:`~pipeline.arena.layout.LayoutError`.
"""

from collections.abc import Mapping
from typing import Any

from pipeline.arena.gym_env import ArenaEnv
from pipeline.arena.vector_env import ArenaVectorEnv
from pipeline.core.config import known_options
from pipeline.design.family import arena_spec, load_family, sample_layout


def family_arena(
    family: str | None,
    seed: int,
    params: Mapping[str, Any],
    robot: Mapping[str, Any] | None = None,
    rf: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The ``conf/arena`` mapping of the family's layout for ``params`` and ``seed``.

    Raises:
        ValueError: without a family, or for an unknown one or parameter (one line each).

    """
    if family is None:
        known = ", ".join(known_options("arena_family"))
        raise ValueError(f"urf/Family-v0 needs family=<name>, one of: {known}")
    cfg = load_family(family)
    layout = sample_layout(cfg, params, int(seed), robot=robot, rf=rf)
    return arena_spec(layout, int(cfg["copies"]))


def family_env(
    family: str | None = None,
    seed: int = 0,
    render_mode: str | None = None,
    robot: Mapping[str, Any] | None = None,
    rf: Mapping[str, Any] | None = None,
    **params: Any,
) -> ArenaEnv:
    """One env in the family's layout for ``params`` (defaults for the rest) and ``seed``."""
    arena = family_arena(family, seed, params, robot, rf)
    return ArenaEnv(arena, render_mode=render_mode, robot=robot, rf=rf)


def family_vector_env(
    num_envs: int,
    family: str | None = None,
    seed: int = 0,
    render_mode: str | None = None,
    max_episode_steps: int | None = None,
    robot: Mapping[str, Any] | None = None,
    rf: Mapping[str, Any] | None = None,
    **params: Any,
) -> ArenaVectorEnv:
    """``num_envs`` copies of that layout in one PyBullet world (an :class:`ArenaVectorEnv`)."""
    arena = family_arena(family, seed, params, robot, rf)
    return ArenaVectorEnv(
        num_envs, arena, render_mode, max_episode_steps, rf=None if rf is None else dict(rf),
        robot=robot,
    )  # fmt: skip
