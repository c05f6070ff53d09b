"""Experience of a policy in an arena: every transition, recorded while ``evaluate`` runs it.

:class:`RecordingBatch` wraps an :class:`~pipeline.arena.episodes.ArenaBatch` (or anything
with its interface, e.g. a :class:`~pipeline.skills.env.SkillEnv`) and records each
transition of a copy between its ``reset`` and the tick that ends its episode, so
:func:`~pipeline.arena.evaluate.evaluate` drives the rollouts and no second episode loop
exists. The recorded :class:`Experience` feeds the exits of the skill RF, the start poses
of M', the visit counts of verification and the estimated model of M.

Raw observations are always recorded (a DQN's skill lives on them); the tabular states
``s``/``s_next`` only when a discretisation is given, else they are -1.
"""

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import Step
from pipeline.arena.evaluate import Evaluation, Policy, evaluate


@dataclass(frozen=True)
class Experience:
    """Transitions ``(s, a, r, s_next)`` in the order they happened, with poses and ends.

    ``obs``/``obs_next`` are the raw observations (n, 11) before and after, ``s``/``s_next``
    their tabular states (-1 without a discretisation). ``terminated`` marks transitions
    into a terminal state of M (light or boundary), ``truncated`` the time limit; ``pose``
    is the pose before the transition and ``pose_next`` after it; ``t`` the ticks of the
    episode before the transition (what the oracle needs to replay it from ``pose``).
    """

    s: np.ndarray
    a: np.ndarray
    r: np.ndarray
    s_next: np.ndarray
    obs: np.ndarray
    obs_next: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    reached: np.ndarray
    pose: np.ndarray
    pose_next: np.ndarray
    t: np.ndarray

    def __len__(self) -> int:
        return len(self.s)

    def arrays(self, prefix: str = "") -> dict[str, np.ndarray]:
        """The fields as a dict of arrays (for :func:`pipeline.core.io.save_npz`)."""
        return {prefix + f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], prefix: str = "") -> "Experience":
        """Inverse of :meth:`arrays`."""
        return cls(**{f.name: arrays[prefix + f.name] for f in fields(cls)})

    def select(self, mask: np.ndarray) -> "Experience":
        """The transitions where ``mask`` is true."""
        return Experience(**{f.name: getattr(self, f.name)[mask] for f in fields(self)})


_EMPTY = {
    "s": np.zeros(0, dtype=np.int64),
    "a": np.zeros(0, dtype=np.int64),
    "r": np.zeros(0),
    "s_next": np.zeros(0, dtype=np.int64),
    "terminated": np.zeros(0, dtype=bool),
    "truncated": np.zeros(0, dtype=bool),
    "reached": np.zeros(0, dtype=bool),
    "pose": np.zeros((0, 3)),
    "pose_next": np.zeros((0, 3)),
    "t": np.zeros(0, dtype=np.int64),
}


class RecordingBatch:
    """An ArenaBatch-like wrapper that records the transitions of live episodes.

    A copy is live from its ``reset`` until a tick terminates or truncates it; ticks of idle
    copies (which ``evaluate`` keeps stepping) are not recorded. Every other attribute is
    that of the wrapped batch.
    """

    def __init__(self, batch: Any, disc: Discretiser | None = None):
        self.batch, self.disc = batch, disc
        self._live = np.zeros(batch.copies, dtype=bool)
        self._obs = np.zeros((batch.copies, 2 + batch.robot.n_sensors), dtype=np.float32)
        self._chunks: list[dict[str, np.ndarray]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.batch, name)

    def reset(self, idx: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """Reset copies ``idx`` of the wrapped batch; they are live from now on."""
        obs = self.batch.reset(idx, pose)
        self._live[idx] = True
        self._obs = np.array(obs, copy=True)
        return obs

    def step(self, actions: np.ndarray) -> Step:
        """Step the wrapped batch and record the transitions of the live copies."""
        actions = np.asarray(actions)
        pose = np.array(self.batch.pose, copy=True)
        t = np.array(self.batch.t, dtype=np.int64, copy=True)
        out = self.batch.step(actions)
        live = np.flatnonzero(self._live)
        obs, obs_next = self._obs[live], np.array(out.obs[live], dtype=np.float32)
        self._chunks.append(
            {
                "s": self._states(obs),
                "a": actions[live].astype(np.int64),
                "r": out.reward[live].astype(np.float64),
                "s_next": self._states(obs_next),
                "obs": obs,
                "obs_next": obs_next,
                "terminated": out.terminated[live],
                "truncated": out.truncated[live],
                "reached": out.reached[live],
                "pose": pose[live],
                "pose_next": np.array(self.batch.pose[live], copy=True),
                "t": t[live],
            }
        )
        self._live[out.terminated | out.truncated] = False
        self._obs = np.array(out.obs, copy=True)
        return out

    def _states(self, obs: np.ndarray) -> np.ndarray:
        if self.disc is None:
            return np.full(len(obs), -1, dtype=np.int64)
        return self.disc(obs)

    def experience(self) -> Experience:
        """Everything recorded so far, in order."""
        if not self._chunks:
            no_obs = np.zeros((0, self._obs.shape[1]), dtype=np.float32)
            return Experience(**_EMPTY, obs=no_obs, obs_next=no_obs)
        return Experience(
            **{
                f.name: np.concatenate([c[f.name] for c in self._chunks])
                for f in fields(Experience)
            }
        )


def behaviour_policy(
    greedy_policy: Policy, n_actions: int, epsilon: float, rng: np.random.Generator
) -> Policy:
    """Epsilon-greedy around a greedy policy (a random action with probability ``epsilon``)."""

    def act(obs: np.ndarray) -> np.ndarray:
        best = greedy_policy(obs)
        if epsilon <= 0:
            return best
        explore = rng.random(len(best)) < epsilon
        return np.where(explore, rng.integers(0, n_actions, len(best)), best)

    return act


def record_rollouts(
    batch: Any, disc: Discretiser | None, policy: Policy, starts: np.ndarray
) -> tuple[Experience, Evaluation]:
    """One episode of ``policy`` from each start: its transitions and its evaluation."""
    recorder = RecordingBatch(batch, disc)
    ev = evaluate(recorder, policy, starts, record=0)
    return recorder.experience(), ev
