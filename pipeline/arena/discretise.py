"""Discretisation of the 11 sensor values into one tabular state index.

``state = ((dist_bin * angle_bins) + angle_bin) * 2**n_sensors + near_pattern`` where

- ``dist_bin``: index of ``light_dist`` among ``dist_edges`` (``len(dist_edges) + 1`` bins);
- ``angle_bin``: ``angle_bins`` equal sectors of the light bearing, the middle one centred
  on "straight ahead" (so left and right are symmetric);
- ``near_pattern``: bit ``i`` set when proximity ray ``i`` reads less than ``near``.

Defaults (``conf/agent/qlearning.yaml``): 5 x 8 x 2**9 = 20,480 states.
"""

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Discretiser:
    """Maps observations (K, 2 + n_sensors) to state indices (K,)."""

    dist_edges: tuple[float, ...]
    angle_bins: int
    near: float
    n_sensors: int

    def __post_init__(self) -> None:
        if list(self.dist_edges) != sorted(self.dist_edges) or not self.dist_edges:
            raise ValueError(f"agent.dist_edges must be increasing, got {self.dist_edges}")
        if self.angle_bins < 1 or self.near <= 0 or self.n_sensors < 1:
            raise ValueError("agent.angle_bins >= 1, agent.near > 0 and n_sensors >= 1 needed")

    @property
    def n_states(self) -> int:
        """Number of discrete states."""
        return (len(self.dist_edges) + 1) * self.angle_bins * 2**self.n_sensors

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """State indices (int64) of observations ``obs``."""
        obs = np.asarray(obs)
        dist_bin = np.searchsorted(np.asarray(self.dist_edges), obs[:, 0], side="right")
        width = 2 * np.pi / self.angle_bins
        angle_bin = np.floor((obs[:, 1] + np.pi + width / 2) / width).astype(np.int64)
        angle_bin %= self.angle_bins
        bits = (obs[:, 2 : 2 + self.n_sensors] < self.near).astype(np.int64)
        pattern = bits @ (1 << np.arange(self.n_sensors, dtype=np.int64))
        return ((dist_bin * self.angle_bins + angle_bin) << self.n_sensors) | pattern

    def to_dict(self) -> dict[str, Any]:
        """A plain dict that :meth:`from_dict` turns back into an equal discretiser."""
        d = asdict(self)
        d["dist_edges"] = list(self.dist_edges)
        return d

    @classmethod
    def from_agent(cls, agent: Mapping[str, Any], n_sensors: int) -> "Discretiser":
        """The discretisation an agent config (``conf/agent/qlearning.yaml``) asks for."""
        return cls(
            tuple(float(e) for e in agent["dist_edges"]),
            int(agent["angle_bins"]),
            float(agent["near"]),
            n_sensors,
        )

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Discretiser":
        """Inverse of :meth:`to_dict`."""
        return cls(
            tuple(float(e) for e in d["dist_edges"]),
            int(d["angle_bins"]),
            float(d["near"]),
            int(d["n_sensors"]),
        )
