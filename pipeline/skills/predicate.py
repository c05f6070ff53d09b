"""A skill: a named predicate on observations that picks ``S_skill`` (``conf/skill/*.yaml``).

The predicate is "some of the chosen proximity rays read below ``threshold``". On the
tabular discretisation (:class:`~pipeline.arena.discretise.Discretiser`) a ray is only
known to be below ``near`` or not, so the predicate is exact there only when
``threshold == near``: it is then "the near-pattern has one of the chosen bits set".
:func:`skill_states` refuses any other threshold instead of silently rounding it.

The universal reward is 0 on every transition that does not end the episode, and the
episode ends exactly where eq. 1 pays (light reached, boundary left). Terminal
transitions are therefore always *exits* of the skill (see :mod:`pipeline.skills.env`):
no terminal state is ever a skill state, whatever its discrete index.
"""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.arena.discretise import Discretiser

#: How close ``threshold`` must be to the discretisation's ``near`` to count as equal.
THRESHOLD_TOL = 1e-9


@dataclass(frozen=True)
class Skill:
    """``S_skill``: observations where one of the rays ``sensors`` reads below ``threshold``.

    Attributes:
        name: The skill's name (the ``conf/skill`` file name).
        sensors: Indices of the proximity rays that count.
        threshold: Distance (metres) below which a ray counts as "near".

    """

    name: str
    sensors: tuple[int, ...]
    threshold: float

    def __post_init__(self) -> None:
        if not self.sensors or len(set(self.sensors)) != len(self.sensors):
            raise ValueError(f"skill {self.name}: skill.sensors must list distinct ray indices")
        if min(self.sensors) < 0:
            raise ValueError(f"skill {self.name}: skill.sensors must be >= 0, got {self.sensors}")
        if not self.threshold > 0:
            raise ValueError(f"skill {self.name}: skill.threshold must be > 0")

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], n_sensors: int) -> "Skill":
        """Build from one ``conf/skill`` mapping; ``sensors: all`` means every ray."""
        name = str(d.get("name", "?"))
        unknown = sorted(set(d) - {"name", "sensors", "threshold"})
        if unknown:
            raise ValueError(
                f"skill {name}: unknown key(s) {unknown}; known: name, sensors, threshold"
            )
        sensors = d.get("sensors", "all")
        ids = tuple(range(n_sensors)) if sensors == "all" else tuple(int(i) for i in sensors)
        if ids and max(ids) >= n_sensors:
            raise ValueError(
                f"skill {name}: skill.sensors {list(ids)} must lie in [0, {n_sensors}) "
                f"(the robot has {n_sensors} proximity rays)"
            )
        if "threshold" not in d:
            raise ValueError(f"skill {name}: skill.threshold is missing")
        return cls(name, ids, float(d["threshold"]))

    def to_dict(self) -> dict[str, Any]:
        """A plain dict that :meth:`from_dict` turns back into an equal skill."""
        return {"name": self.name, "sensors": list(self.sensors), "threshold": self.threshold}

    def holds(self, obs: np.ndarray) -> np.ndarray:
        """Bool (K,): whether observations ``obs`` (K, 2 + n_sensors) satisfy the predicate."""
        readings = np.asarray(obs)[:, 2 + np.asarray(self.sensors)]
        return np.any(readings < self.threshold, axis=1)


def skill_states(skill: Skill, disc: Discretiser) -> np.ndarray:
    """The tabular ``S_skill``: bool ``[disc.n_states]``, exactly :meth:`Skill.holds` per state.

    Raises:
        ValueError: if ``skill.threshold`` differs from ``disc.near`` (it cannot be
            expressed on this discretisation) or a sensor index is out of range.

    """
    if abs(skill.threshold - disc.near) > THRESHOLD_TOL:
        raise ValueError(
            f"skill {skill.name}: threshold {skill.threshold} cannot be expressed on the "
            f"discretisation, whose rays only tell below/above near={disc.near}; "
            f"set skill.threshold={disc.near} or train with agent.near={skill.threshold}"
        )
    if max(skill.sensors) >= disc.n_sensors:
        raise ValueError(
            f"skill {skill.name}: sensors {list(skill.sensors)} out of range for "
            f"{disc.n_sensors} rays"
        )
    bits = int(np.sum(1 << np.asarray(skill.sensors, dtype=np.int64)))
    pattern = np.arange(disc.n_states, dtype=np.int64) & ((1 << disc.n_sensors) - 1)
    return (pattern & bits) != 0
