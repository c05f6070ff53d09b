"""Gymnasium vector face of the arenas: K copies in ONE PyBullet world.

``gym.make_vec("urf/Obstacles-v0", num_envs=64, vectorization_mode="vector_entry_point")``
gives an :class:`ArenaVectorEnv`: one :class:`~pipeline.arena.episodes.ArenaBatch` of K
copies, stepped in one tick (one contact query and one ray batch for all K), instead of K
single envs with a PyBullet client each (``vectorization_mode="sync"`` or ``"async"``).

It returns what ``SyncVectorEnv`` of K :class:`~pipeline.arena.gym_env.ArenaEnv` returns
with ``autoreset_mode=SAME_STEP`` from the same seeds, bit for bit, infos included
(``tests/test_vector_env.py``): a copy whose episode ends is reset within the same
``step``, and that step reports the new episode's first observation, with the last one in
``infos["final_obs"]`` and the last step's info in ``infos["final_info"]``.
"""

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.arena.gym_env import ArenaEnv, frame, observation_space
from pipeline.core.config import load_group

#: The keys of a step's info (as :class:`~pipeline.arena.gym_env.ArenaEnv` names them).
INFO_KEYS = ("reached_light", "blocked")


def copy_seeds(seed: int | Sequence[int | None] | None, n: int) -> list[int | None]:
    """One seed per copy, as ``SyncVectorEnv`` reads them: ``seed + i``, a list, or ``None``.

    Raises:
        ValueError: for a list whose length is not ``n``.

    """
    if seed is None:
        return [None] * n
    if isinstance(seed, int | np.integer):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"reset(seed=[...]) needs one seed per copy: {n}, got {len(seeds)}")
    return seeds


def masked_info(values: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, np.ndarray]:
    """A vector info: each key's values where ``mask`` (its default elsewhere), ``_key`` = mask."""
    info: dict[str, np.ndarray] = {}
    for key, value in values.items():
        info[key] = np.where(mask, value, np.zeros_like(value))
        info[f"_{key}"] = mask.copy()
    return info


def step_infos(
    obs: np.ndarray, reached: np.ndarray, blocked: np.ndarray, ended: np.ndarray
) -> dict[str, Any]:
    """The infos of a same-step autoreset tick, laid out as ``SyncVectorEnv`` lays them out.

    Copies still running report their step's info; copies that ended report the new
    episode's (empty) reset info, and their last observation and step info under
    ``final_obs`` and ``final_info`` (an object array, ``None`` for the running copies).
    """
    values = dict(zip(INFO_KEYS, (reached, blocked), strict=True))
    infos: dict[str, Any] = {}
    if ended.any():
        final_obs = np.full(len(obs), None, dtype=object)
        for k in np.flatnonzero(ended):
            final_obs[k] = obs[k].copy()
        infos |= {"final_obs": final_obs, "_final_obs": ended.copy()}
        infos |= {"final_info": masked_info(values, ended), "_final_info": ended.copy()}
    if not ended.all():
        infos |= masked_info(values, ~ended)
    return infos


class ArenaVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` copies of an arena in one PyBullet client, as a Gymnasium vector env.

    The same robot, observations, actions, rewards and episode ends as
    :class:`~pipeline.arena.gym_env.ArenaEnv` (whose docstring describes them), per copy.

    ## Autoreset
    ``metadata["autoreset_mode"]`` is ``AutoresetMode.SAME_STEP``: :meth:`step` resets every
    copy that terminated or was truncated before it returns. Its observation is then the
    new episode's first; ``infos["final_obs"][k]`` (where ``infos["_final_obs"][k]``) is the
    last observation of the episode that ended, ``infos["final_info"]`` that step's info.

    ## Time limit
    A copy is truncated after ``rf.max_steps`` ticks (``conf/rf/universal.yaml``), or after
    ``max_episode_steps`` when that is shorter (``gym.make_vec`` passes the id's, 500).

    ## Seeding
    Each copy draws its starts from a generator of its own. ``reset(seed=s)`` seeds copy
    ``k`` with ``s + k`` (a list gives each copy its seed), as ``SyncVectorEnv`` seeds K
    single envs, so copy ``k`` runs the episodes a single env reset with ``s + k`` runs.
    ``reset(options={"pose": ...})`` places the robots exactly: one ``(x, y, yaw)`` for all
    copies or one per copy, ``(num_envs, 3)``.

    ## Rendering
    ``render_mode="rgb_array"``: :meth:`render` draws copy :attr:`render_copy` (default 0).
    """

    metadata = {**ArenaEnv.metadata, "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(
        self,
        num_envs: int,
        arena: str | dict[str, Any] = "open",
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        rf: dict[str, Any] | None = None,
        **overrides: Any,
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}: ask for at least one copy")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        rf = dict(rf or load_group("rf", "universal"))
        if max_episode_steps is not None:  # gym.make_vec passes the spec's time limit
            rf["max_steps"] = min(int(rf["max_steps"]), int(max_episode_steps))
        self.num_envs, self.render_mode, self.render_copy = int(num_envs), render_mode, 0
        self._batch = make_arena_batch(arena, copies=self.num_envs, rf=rf, **overrides)
        self.single_observation_space = observation_space(self._batch)
        self.single_action_space = gym.spaces.Discrete(self._batch.robot.n_actions)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._obs = self._batch.obs

    @property
    def batch(self) -> ArenaBatch:
        """The :class:`~pipeline.arena.episodes.ArenaBatch` the copies live in."""
        return self._batch

    def _rng(self, k: int) -> np.random.Generator:
        if self._rngs[k] is None:  # no seed given yet: a random one, as gym.Env draws it
            self._rngs[k] = seeding.np_random()[0]
        return self._rngs[k]

    def _starts(self, copies: np.ndarray) -> np.ndarray:
        """One start per copy, each drawn from that copy's own generator."""
        return np.concatenate([self._batch.sample_starts(self._rng(k), 1) for k in copies])

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode in every copy (at ``options["pose"]`` or at random starts)."""
        for k, s in enumerate(copy_seeds(seed, self.num_envs)):
            if s is not None:
                self._rngs[k] = seeding.np_random(s)[0]
        every = np.arange(self.num_envs)
        if options and options.get("pose") is not None:
            pose = np.broadcast_to(np.asarray(options["pose"], np.float64), (self.num_envs, 3))
            self._batch.check_poses(every, pose)
        else:
            pose = self._starts(every)
        self._obs = self._batch.reset(every, pose).copy()
        return self._obs.copy(), {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One tick of every copy; copies whose episode ended start a new one (same step)."""
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,) or not self.action_space.contains(
            actions.astype(np.int64)
        ):
            raise ValueError(
                f"actions must be {self.num_envs} integers in 0..{self.single_action_space.n - 1}"
                f" (one per copy), got {actions!r}"
            )
        out = self._batch.step(actions.astype(np.int64))
        ended = out.terminated | out.truncated
        infos = step_infos(out.obs, out.reached, out.blocked, ended)
        obs = out.obs
        if ended.any():
            done = np.flatnonzero(ended)
            obs = self._batch.reset(done, self._starts(done))
        self._obs = obs.copy()
        return self._obs.copy(), out.reward.copy(), out.terminated, out.truncated, infos

    def render(self) -> np.ndarray | None:
        """Copy :attr:`render_copy` as an (H, W, 3) uint8 array (``rgb_array``), else None."""
        if self.render_mode is None:
            return None
        return frame(self._batch, self.render_copy, self._obs[self.render_copy])

    def close_extras(self, **kwargs: Any) -> None:
        """Release the PyBullet client."""
        self._batch.close()
