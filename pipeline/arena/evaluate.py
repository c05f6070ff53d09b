"""Greedy evaluation from a fixed list of starts, with recorded trajectories."""

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pipeline.arena.episodes import ArenaBatch

Policy = Callable[[np.ndarray], np.ndarray]  # observations (K, 11) -> actions (K,)


@dataclass
class Evaluation:
    """Per-episode outcomes of an evaluation and the first few trajectories."""

    success: np.ndarray
    returns: np.ndarray
    steps: np.ndarray
    trajectories: list[np.ndarray] = field(default_factory=list)  # each (T+1, 3) poses

    def metrics(self) -> dict[str, float]:
        """``eval/*`` metrics."""
        return {
            "eval/success_rate": float(self.success.mean()),
            "eval/mean_return": float(self.returns.mean()),
            "eval/mean_steps": float(self.steps.mean()),
            "eval/episodes": float(len(self.success)),
        }


def evaluate(batch: ArenaBatch, policy: Policy, starts: np.ndarray, record: int = 20) -> Evaluation:
    """Run one episode from each start pose (n, 3) with ``policy``, K episodes at a time.

    A copy that finishes takes the next start in the list, so the outcome depends only
    on the starts and the policy, not on K. Idle copies (no start left) keep stepping and
    are ignored. Trajectories of the first ``record`` starts
    are kept.
    """
    n, k = len(starts), batch.copies
    success = np.zeros(n, dtype=bool)
    returns, steps = np.zeros(n), np.zeros(n, dtype=np.int64)
    paths: dict[int, list[np.ndarray]] = {}
    episode = np.full(k, -1)  # which start each copy runs; -1 = idle
    first = min(k, n)
    episode[:first] = np.arange(first)
    obs = batch.reset(np.arange(first), starts[:first])
    next_start = first

    def note_poses(copies: np.ndarray) -> None:
        for c in copies[episode[copies] < record]:
            paths.setdefault(int(episode[c]), []).append(batch.pose[c].copy())

    note_poses(np.arange(first))
    while (episode >= 0).any():
        out = batch.step(policy(obs))
        live = np.flatnonzero(episode >= 0)
        returns[episode[live]] += out.reward[live]
        steps[episode[live]] += 1
        note_poses(live)
        done = live[(out.terminated | out.truncated)[live]]
        success[episode[done]] = out.reached[done]
        obs = out.obs
        episode[done] = -1
        refill = done[: max(0, n - next_start)]
        if len(refill):
            episode[refill] = np.arange(next_start, next_start + len(refill))
            next_start += len(refill)
            obs = batch.reset(refill, starts[episode[refill]])
            note_poses(refill)
    trajectories = [np.array(paths[i]) for i in sorted(paths)]
    return Evaluation(success, returns, steps, trajectories)
