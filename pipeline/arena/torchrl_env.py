"""TorchRL face of the arenas: a batched :class:`~torchrl.envs.EnvBase` over :class:`ArenaBatch`.

One env is K arena copies in one PyBullet client (``batch_size=[K]``); a TorchRL collector
steps all K at once and resets only the copies whose episode ended (``"_reset"`` mask).
It wraps the same :class:`~pipeline.arena.episodes.ArenaBatch` as the Gymnasium env and
the tabular learner: the same robot, sensors, universal RF and time limit.

Observation transform (:class:`ObsTransform`, saved with every network): the 11 raw sensor
values ``[light_dist, light_angle, prox_0 .. prox_8]`` become
``[light_dist / k_max, light_angle / pi, prox_i / sensor_range]``, i.e. roughly [0, 1],
[-1, 1] and [0, 1]. It is a fixed affine scaling (no running statistics), so a network
trained in one arena reads observations of another arena the same way.
"""

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from pipeline.arena.episodes import ArenaBatch


@dataclass(frozen=True)
class ObsTransform:
    """Raw observation (n, 11) -> network input: divide by ``(k_max, pi, range, ...)``."""

    k_max: float
    sensor_range: float
    n_sensors: int

    @classmethod
    def for_batch(cls, batch: ArenaBatch) -> "ObsTransform":
        """The transform of an arena batch's RF and robot."""
        return cls(batch.rf.k_max, batch.robot.sensor_range, batch.robot.n_sensors)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "ObsTransform":
        """Inverse of :meth:`to_dict`."""
        return cls(float(d["k_max"]), float(d["sensor_range"]), int(d["n_sensors"]))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able record (saved beside the network)."""
        return {"kind": "scale", **asdict(self)}

    @property
    def scale(self) -> np.ndarray:
        """The divisor of each observation component."""
        return np.array([self.k_max, np.pi] + [self.sensor_range] * self.n_sensors, np.float32)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Normalised float32 observations of the same shape."""
        return (np.asarray(obs, dtype=np.float32) / self.scale).astype(np.float32)


class ArenaTorchEnv(EnvBase):
    """K copies of an arena under the universal RF, as a batched TorchRL env.

    Keys: ``observation`` (K, 11) float32 (normalised, see :class:`ObsTransform`);
    ``action`` (K,) int64 in ``0..n_actions-1`` (categorical); ``reward`` (K, 1) float32
    (eq. 1, unscaled); ``done``/``terminated``/``truncated`` (K, 1) bool (terminated at the
    light or outside the boundary, truncated at ``rf.max_steps``); ``reached`` (K, 1) bool,
    the light was reached on this step (success). Starts are drawn from the layout's start
    region with the env's own generator (:meth:`set_seed`).
    """

    def __init__(self, batch: ArenaBatch, seed: int = 0):
        k = batch.copies
        super().__init__(batch_size=torch.Size([k]), device="cpu")
        self.arena = batch
        self.transform = ObsTransform.for_batch(batch)
        self.rng = np.random.default_rng(seed)
        n_obs = 2 + batch.robot.n_sensors
        diag = float(np.hypot(*np.subtract(batch.layout.boundary[2:], batch.layout.boundary[:2])))
        high = self.transform(
            np.array([diag + 1.0, np.pi] + [batch.robot.sensor_range] * (n_obs - 2))
        )
        low = self.transform(np.array([0.0, -np.pi] + [0.0] * (n_obs - 2)))
        flag = Categorical(2, shape=(k, 1), dtype=torch.bool)
        self.observation_spec = Composite(
            observation=Bounded(
                torch.as_tensor(low).expand(k, n_obs),
                torch.as_tensor(high).expand(k, n_obs),
                shape=(k, n_obs),
                dtype=torch.float32,
            ),
            reached=flag.clone(),
            shape=(k,),
        )
        self.action_spec = Categorical(batch.robot.n_actions, shape=(k,), dtype=torch.int64)
        self.reward_spec = Unbounded(shape=(k, 1), dtype=torch.float32)
        self.done_spec = Composite(
            done=flag.clone(), terminated=flag.clone(), truncated=flag.clone(), shape=(k,)
        )

    def _set_seed(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)

    def _obs(self, obs: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(self.transform(obs))

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        k = self.arena.copies
        mask = None if tensordict is None else tensordict.get("_reset", None)
        idx = np.arange(k) if mask is None else np.flatnonzero(mask.reshape(k).numpy())
        obs = self.arena.reset(idx, self.arena.sample_starts(self.rng, len(idx)))
        false = torch.zeros(k, 1, dtype=torch.bool)
        return TensorDict(
            observation=self._obs(obs),
            reached=false.clone(),
            done=false.clone(),
            terminated=false.clone(),
            truncated=false.clone(),
            batch_size=self.batch_size,
        )

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        out = self.arena.step(tensordict.get("action").reshape(-1).numpy())
        terminated = torch.from_numpy(out.terminated).unsqueeze(-1)
        truncated = torch.from_numpy(out.truncated).unsqueeze(-1)
        return TensorDict(
            observation=self._obs(out.obs),
            reward=torch.from_numpy(out.reward.astype(np.float32)).unsqueeze(-1),
            reached=torch.from_numpy(out.reached).unsqueeze(-1),
            done=terminated | truncated,
            terminated=terminated,
            truncated=truncated,
            batch_size=self.batch_size,
        )

    def close(self, *, raise_if_closed: bool = True) -> None:
        """Release the PyBullet client."""
        if not self.is_closed:
            self.arena.close()
        super().close(raise_if_closed=raise_if_closed)
