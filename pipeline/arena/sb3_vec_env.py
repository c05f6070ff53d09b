"""Stable-Baselines3 face of the vector env: :class:`SB3VecEnv` over a Gymnasium ``VectorEnv``.

SB3 (2.9) steps its own ``VecEnv`` and has no wrapper for a Gymnasium 1.x ``VectorEnv``;
this is one, for vector envs that autoreset in the same step, as
:class:`~pipeline.arena.vector_env.ArenaVectorEnv` does, which is SB3's own convention::

    from stable_baselines3 import DQN
    from stable_baselines3.common.vec_env import VecMonitor

    envs = gym.make_vec("urf/Obstacles-v0", num_envs=64, vectorization_mode="vector_entry_point")
    DQN("MlpPolicy", VecMonitor(SB3VecEnv(envs))).learn(100_000)

The infos become SB3's list of dicts: each copy's step info, and for a copy whose episode
ended ``terminal_observation`` (the last observation, which the replay buffer bootstraps
from) and ``TimeLimit.truncated``. Needs ``stable-baselines3`` (in the ``dev`` extras).
"""

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices


def copy_infos(
    infos: dict[str, Any], terminated: np.ndarray, truncated: np.ndarray
) -> list[dict[str, Any]]:
    """Gymnasium's vector infos (arrays with ``_key`` masks) as SB3's list of per-copy dicts."""
    ended = terminated | truncated
    out: list[dict[str, Any]] = []
    for k in range(len(ended)):
        source = infos.get("final_info", {}) if ended[k] else infos
        info = {
            key: value[k]
            for key, value in source.items()
            if not key.startswith("_") and source.get(f"_{key}", np.zeros(len(ended)))[k]
        }
        if ended[k]:
            info["terminal_observation"] = infos["final_obs"][k]
            info["TimeLimit.truncated"] = bool(truncated[k] and not terminated[k])
        out.append(info)
    return out


class SB3VecEnv(VecEnv):
    """A Gymnasium vector env (same-step autoreset) as an SB3 ``VecEnv``.

    Raises:
        ValueError: for a vector env whose ``metadata["autoreset_mode"]`` is not
            ``SAME_STEP`` (make a ``SyncVectorEnv`` with ``autoreset_mode=SAME_STEP``).

    """

    def __init__(self, venv: gym.vector.VectorEnv):
        mode = venv.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(
                f"SB3VecEnv needs a vector env that autoresets in the same step, got {mode}: "
                "pass vector_kwargs={'autoreset_mode': AutoresetMode.SAME_STEP} to gym.make_vec"
            )
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions = np.zeros(venv.num_envs, dtype=np.int64)

    def reset(self) -> np.ndarray:
        """Reset every copy, with the seeds that :meth:`seed` set (then forgotten)."""
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._options[0] if all(o == self._options[0] for o in self._options) else None
        obs, infos = self.venv.reset(seed=seeds, options=options or None)
        self.reset_infos = copy_infos(infos, *np.zeros((2, self.num_envs), dtype=bool))
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Keep the actions for :meth:`step_wait`."""
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every copy: ``(obs, rewards, dones, infos)`` in SB3's layout."""
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        return obs, rewards.astype(np.float32), dones, copy_infos(infos, terminated, truncated)

    def close(self) -> None:
        """Close the vector env."""
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """The vector env's one frame (the copy it renders)."""
        return [self.venv.render()]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The vector env's attribute, once per copy asked for (the copies share it)."""
        return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the vector env (shared by every copy)."""
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        """Call a method of the vector env once (its copies have no methods of their own)."""
        return [getattr(self.venv, method_name)(*method_args, **kwargs)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """No copy is wrapped: there are no single envs to wrap."""
        return [False for _ in self._get_indices(indices)]
