"""The tabular agent's Ray arena workers (``parallel=ray``).

Scheme: each of the W :class:`ArenaWorker` actors owns one PyBullet client with K arena
copies. A round: the learner ``ray.put``s the Q-table once; every worker acts
epsilon-greedily on it for ``round_ticks`` ticks and sends back its transitions (state
indices, actions, rewards, successors, terminal flags); the learner applies them tick by
tick, the W*K transitions of one tick in one averaged update
(:func:`~pipeline.agents.tabular.learner.learn`). The learner submits the next round before
it applies the one it got, so the workers collect while it learns. Only the acting policy
is stale (by at most two rounds); the updates are the single-process ones over W*K copies.

A worker that dies is restarted by Ray (``max_restarts``) and its round is collected
again, so the job keeps its full step budget; a worker that cannot be restarted, or a
round that takes longer than ``round_timeout_s``, fails the job with a clear message.
"""

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import ray
from ray.exceptions import ActorDiedError, ActorUnavailableError

from pipeline.agents.tabular.learner import Collector, Rollout
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import make_arena_batch
from pipeline.core.parallel import start_actors, stop_actors

log = logging.getLogger(__name__)


class ArenaWorker:
    """A Ray actor: one PyBullet client with K copies and a :class:`Collector` on it."""

    def __init__(
        self,
        arena: Mapping[str, Any],
        robot: Mapping[str, Any],
        rf: Mapping[str, Any],
        disc: Mapping[str, Any],
        seed: int,
        index: int,
        num_threads: int,
    ):
        batch = make_arena_batch(arena, robot=robot, rf=rf, num_threads=num_threads)
        self.collector = Collector(
            batch, Discretiser.from_dict(disc), np.random.default_rng([seed, index])
        )

    def collect(self, q: np.ndarray, epsilon: float, ticks: int) -> Rollout:
        """One round of experience on the Q-table ``q``."""
        return self.collector.collect(q, epsilon, ticks)

    def node_id(self) -> str:
        """The Ray node this worker runs on."""
        return ray.get_runtime_context().get_node_id()


@dataclass
class Round:
    """A submitted round: its inputs (to collect again after a restart) and the open calls."""

    q_ref: Any
    epsilon: float
    ticks: int
    pending: dict[Any, int]  # object ref -> worker index


class RaySource:
    """W Ray arena workers; quacks like :class:`~pipeline.agents.tabular.learner.LocalSource`."""

    def __init__(
        self,
        arena: Mapping[str, Any],
        robot: Mapping[str, Any],
        rf: Mapping[str, Any],
        disc: Discretiser,
        seed: int,
        parallel: Mapping[str, Any],
    ):
        self.max_restarts = int(parallel["max_restarts"])
        self.timeout_s = float(parallel["round_timeout_s"])
        self.restarts = 0
        self.group, self.actors = start_actors(
            ArenaWorker,
            lambda i: (arena, robot, rf, disc.to_dict(), seed, i, int(parallel["ray_threads"])),
            int(parallel["workers"]),
            float(parallel["cpus_per_worker"]),
            max_restarts=self.max_restarts,
            max_task_retries=0,
        )
        self.copies = len(self.actors) * int(arena["copies"])

    def node_ids(self) -> list[str]:
        """Where each worker runs."""
        return ray.get([a.node_id.remote() for a in self.actors], timeout=self.timeout_s)

    def submit(self, q: np.ndarray, epsilon: float, ticks: int) -> "Round":
        """Start a round on every worker, acting on ``q`` as it is now."""
        q_ref = ray.put(q)
        pending = {a.collect.remote(q_ref, epsilon, ticks): i for i, a in enumerate(self.actors)}
        return Round(q_ref, epsilon, ticks, pending)

    def gather(self, round_: "Round") -> list[Rollout]:
        """The round's rollouts, one per worker, re-collecting the rounds of workers that died."""
        pending = round_.pending
        results: list[Rollout | None] = [None] * len(self.actors)
        restarting: set[int] = set()
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=self.timeout_s)
            if not ready:
                raise RuntimeError(
                    f"no Ray arena worker answered within {self.timeout_s:.0f} s "
                    "(parallel.round_timeout_s); is the cluster overloaded?"
                )
            i = pending.pop(ready[0])
            try:
                results[i] = ray.get(ready[0])
            except ActorDiedError as e:  # Ray gave up: no restarts left, or killed for good
                raise RuntimeError(
                    f"Ray arena worker {i} died and could not be recovered "
                    f"(parallel.max_restarts={self.max_restarts}): {str(e).splitlines()[0]}"
                ) from None
            except ActorUnavailableError:  # died and being restarted by Ray
                if i not in restarting:
                    restarting.add(i)
                    self.restarts += 1
                    log.warning(
                        "Ray arena worker %d died; Ray restarts it and its round is "
                        "collected again (%d restarts so far)",
                        i,
                        self.restarts,
                    )
                time.sleep(0.5)
                retry = self.actors[i].collect.remote(round_.q_ref, round_.epsilon, round_.ticks)
                pending[retry] = i
            else:
                restarting.discard(i)
        return results  # type: ignore[return-value]

    def after_validation(self) -> None:
        """Validation runs in the learner's own batch: nothing to do here."""

    def close(self) -> None:
        """Stop the workers and give their CPUs back."""
        stop_actors(self.group, self.actors)
