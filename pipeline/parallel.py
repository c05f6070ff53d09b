"""Ray workers that own arenas, and tabular Q-learning fed by them.

Scheme (tabular): each of the W :class:`ArenaWorker` actors owns one PyBullet client with
K arena copies. A round: the learner ``ray.put``s the Q-table once; every worker acts
epsilon-greedily on it for ``round_ticks`` ticks and sends back its transitions (state
indices, actions, rewards, successors, terminal flags); the learner applies them tick by
tick, the W*K transitions of one tick in one averaged update (:func:`learn`). Only the
acting policy is stale (by at most one round); the updates are the single-process ones
over W*K copies.

A worker that dies is restarted by Ray (``max_restarts``) and its round is collected
again, so the job keeps its full step budget; a worker that cannot be restarted, or a
round that takes longer than ``round_timeout_s``, fails the job with a clear message.
"""

import logging
import socket
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Any

import numpy as np
import ray
from ray.exceptions import ActorDiedError, ActorUnavailableError
from ray.util.placement_group import PlacementGroup, placement_group, remove_placement_group
from ray.util.scheduling_strategies import PlacementGroupSchedulingStrategy

from pipeline.agents.discretise import Discretiser
from pipeline.agents.tabular import Collector, Rollout
from pipeline.arena.episodes import make_arena_batch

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


class RayPool:
    """W Ray arena workers; quacks like :class:`pipeline.agents.tabular.LocalPool`."""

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
        workers, cpus = int(parallel["workers"]), float(parallel["cpus_per_worker"])
        self.group = reserve(workers, cpus)
        self.actors = [
            ray.remote(ArenaWorker)
            .options(
                num_cpus=cpus,
                max_restarts=self.max_restarts,
                max_task_retries=0,
                scheduling_strategy=PlacementGroupSchedulingStrategy(self.group, i),
            )
            .remote(arena, robot, rf, disc.to_dict(), seed, i, int(parallel["ray_threads"]))
            for i in range(workers)
        ]
        self.copies = len(self.actors) * int(arena["copies"])

    def node_ids(self) -> list[str]:
        """Where each worker runs."""
        return ray.get([a.node_id.remote() for a in self.actors], timeout=self.timeout_s)

    def collect(self, q: np.ndarray, epsilon: float, ticks: int) -> list[Rollout]:
        """One round from every worker, re-collecting the rounds of workers that died."""
        q_ref = ray.put(q)
        pending = {a.collect.remote(q_ref, epsilon, ticks): i for i, a in enumerate(self.actors)}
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
                pending[self.actors[i].collect.remote(q_ref, epsilon, ticks)] = i
            else:
                restarting.discard(i)
        return results  # type: ignore[return-value]

    def after_validation(self) -> None:
        """Validation runs in the learner's own batch: nothing to do here."""

    def close(self) -> None:
        """Stop the workers and give their CPUs back."""
        for a in self.actors:
            ray.kill(a)
        remove_placement_group(self.group)


def reserve(workers: int, cpus: float) -> PlacementGroup:
    """Reserve CPUs for all W workers of a job at once (a placement group, spread over nodes).

    Jobs of a sweep that run as Ray tasks then never hold part of their workers each while
    waiting for the rest (which would deadlock a small cluster): a job gets all its
    workers or waits. Refuses a job that the whole cluster could never fit.
    """
    total = ray.cluster_resources().get("CPU", 0.0)
    if workers * cpus > total:
        raise ValueError(
            f"parallel.workers={workers} x parallel.cpus_per_worker={cpus} needs "
            f"{workers * cpus:g} CPUs but the Ray cluster has {total:g}"
        )
    group = placement_group([{"CPU": cpus}] * workers, strategy="SPREAD")
    if not group.wait(timeout_seconds=1):
        log.info("waiting for %g free Ray CPUs for %d arena workers", workers * cpus, workers)
        ray.get(group.ready())
    return group


def check_reachable(address: str, timeout_s: float = 3.0) -> None:
    """Fail fast (``ValueError``) when nothing listens at a Ray ``host:port``/``ray://`` address.

    ``ray.init`` itself retries an unreachable address for minutes.
    """
    hostport = address.removeprefix("ray://")
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(
            f"parallel.address={address!r} is not 'auto', 'host:port' or 'ray://host:port'"
        )
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as e:
        raise ValueError(
            f"no Ray cluster answers at parallel.address={address!r} ({e}); "
            "start one with `ray start --head` or unset parallel.address"
        ) from None


@contextmanager
def ray_session(parallel: Mapping[str, Any]) -> Iterator[None]:
    """Connect to Ray for one job.

    Inside a Ray task (e.g. a sweep job of Hydra's Ray launcher) the existing connection
    is used. Otherwise ``parallel.address`` unset starts a local Ray with
    ``parallel.num_cpus`` CPUs, and ``auto``, ``host:port`` or ``ray://...`` connects to a
    running cluster. A local Ray is shut down at the end.
    """
    if ray.is_initialized():
        yield
        return
    address = parallel.get("address")
    if address and address != "auto":
        check_reachable(address)
    try:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(
                num_cpus=parallel.get("num_cpus"), include_dashboard=False, log_to_driver=False
            )
    except (ConnectionError, RuntimeError, ValueError) as e:
        raise ValueError(
            f"cannot connect to Ray at parallel.address={address!r}: {e} "
            "(start it with `ray start --head`, or unset parallel.address)"
        ) from e
    try:
        yield
    finally:
        ray.shutdown()
