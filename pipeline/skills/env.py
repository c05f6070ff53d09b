"""``SkillEnv``: the skill MDP M' on the real arena, with the ArenaBatch interface.

Action space:
    The robot's actions (those of the wrapped :class:`~pipeline.arena.episodes.ArenaBatch`).
Observation:
    The robot's 11 sensor values, as in M. M' itself only distinguishes the skill states
    and ``tau``; every observation outside ``S_skill`` ends the episode.
Rewards:
    0 while the robot stays in ``S_skill``; on the transition that leaves it (or ends the
    episode of M at the light or the boundary) the exit reward of the chosen
    :class:`~pipeline.mdp.rules.ExitRule`, read off an :class:`~pipeline.skills.rf.ExitRF`:
    the Q-table of a tabular pi_M (:class:`~pipeline.skills.rf.TabularExits`) or the
    Q-values of raw observations, a DQN's frozen network (:class:`~pipeline.skills.rf.ObsExits`).
Episode end:
    *terminated* on leaving the skill (that is ``tau``) or at a terminal state of M;
    *truncated* at the universal time limit (``rf.max_steps`` ticks after the reset).
Starts:
    :meth:`SkillEnv.sample_starts` draws from a pool of poses where pi_M was in the skill;
    :meth:`SkillEnv.reset` refuses a pose outside ``S_skill``.

Because it offers ``copies``, ``robot``, ``layout``, ``rf``, ``pose``, ``t``,
``sample_starts``, ``reset``, ``step``, ``check_poses`` and ``close``,
:func:`~pipeline.agents.tabular.learner.train_qlearning`,
:func:`~pipeline.arena.evaluate.evaluate`
and the TorchRL env :class:`~pipeline.arena.torchrl_env.ArenaTorchEnv` (so the DQN) drive
it unchanged.
"""

import numpy as np

from pipeline.arena.episodes import ArenaBatch, Step
from pipeline.mdp.rules import ExitRule
from pipeline.skills.rf import ExitRF


class SkillEnv:
    """M' for one skill and one exit rule over the K copies of an :class:`ArenaBatch`."""

    def __init__(
        self,
        batch: ArenaBatch,
        exits: ExitRF,
        rule: ExitRule,
        starts: np.ndarray,
    ):
        """Wrap ``batch``; ``starts`` (n, 3) is the pool of skill start poses.

        Poses of the pool that do not observe a skill state in this batch (a reading can
        sit on the threshold) are dropped once, here.

        Raises:
            ValueError: for a mismatched R' or no usable start pose.

        """
        if exits.n_actions != batch.robot.n_actions:
            raise ValueError(
                f"the skill RF has {exits.n_actions} actions, the robot {batch.robot.n_actions}"
            )
        self.batch, self.exits, self.rule = batch, exits, rule
        self.copies, self.robot = batch.copies, batch.robot
        self.layout, self.rf = batch.layout, batch.rf
        self._obs = np.zeros((batch.copies, 2 + batch.robot.n_sensors), dtype=np.float32)
        self.starts = self._in_skill_poses(np.asarray(starts, dtype=np.float64).reshape(-1, 3))
        if not len(self.starts):
            raise ValueError("no start pose lies in the skill: M' has nowhere to start")

    @property
    def pose(self) -> np.ndarray:
        """(K, 3) current poses."""
        return self.batch.pose

    @property
    def t(self) -> np.ndarray:
        """(K,) ticks since each copy's reset."""
        return self.batch.t

    def in_skill(self, obs: np.ndarray) -> np.ndarray:
        """Bool (n,): whether observations are skill states."""
        return self.exits.in_skill(obs)

    def _in_skill_poses(self, poses: np.ndarray) -> np.ndarray:
        return poses[self.skill_mask(poses)]

    def skill_mask(self, poses: np.ndarray) -> np.ndarray:
        """Bool (n,): whether each pose (n, 3) observes a skill state (M' may start there)."""
        keep = np.zeros(len(poses), dtype=bool)
        for lo in range(0, len(poses), self.copies):
            idx = np.arange(min(self.copies, len(poses) - lo))
            obs = self.batch.reset(idx, poses[lo : lo + len(idx)])[idx]
            keep[lo : lo + len(idx)] = self.in_skill(obs)
        return keep

    def sample_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` start poses drawn uniformly (with replacement) from the skill pool."""
        return self.starts[rng.integers(0, len(self.starts), n)]

    def check_poses(self, idx: np.ndarray, pose: np.ndarray) -> None:
        """Refuse poses outside the boundary or overlapping an obstacle (LayoutError)."""
        self.batch.check_poses(idx, pose)

    def reset(self, idx: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """Start episodes of M' in copies ``idx`` at ``pose`` (n, 3); returns all K obs.

        Raises:
            ValueError: if a pose does not observe a skill state.

        """
        idx = np.asarray(idx)
        obs = self.batch.reset(idx, pose)
        outside = ~self.in_skill(obs[idx])
        if outside.any():
            x, y, yaw = np.asarray(pose, dtype=np.float64).reshape(-1, 3)[np.argmax(outside)]
            raise ValueError(
                f"pose ({x:.3f}, {y:.3f}, {yaw:.3f}) is not in S_skill: M' cannot start there"
            )
        self._obs[idx] = obs[idx]
        return obs

    def step(self, actions: np.ndarray) -> Step:
        """One tick of M' in every copy (finished copies must be reset first)."""
        actions = np.asarray(actions)
        out = self.batch.step(actions)
        left = out.terminated | ~self.in_skill(out.obs)
        if np.any(out.reward[~left] != 0):
            raise ValueError("the universal reward is not 0 inside the skill (eq. 3's premise)")
        reward = np.zeros(self.copies)
        if left.any():
            reward[left] = self.rule.pay(
                self.exits,
                self._obs[left],
                actions[left],
                out.reward[left],
                out.obs[left],
                out.terminated[left],
            )
        self._obs = np.array(out.obs, dtype=np.float32, copy=True)
        return Step(out.obs, reward, left, out.truncated & ~left, out.reached, out.blocked)

    def close(self) -> None:
        """Release the wrapped batch."""
        self.batch.close()
