"""Ray in one place: the session of a job, CPU reservation, reachability, worker actors.

Every Ray worker of the project (the tabular agent's arena workers, the DQN's collection
workers) is started by :func:`start_actors`: W actors of one class, their CPUs reserved
together in one placement group (so the jobs of a sweep never deadlock a small cluster),
stopped by :func:`stop_actors`. :func:`ray_session` connects a job to a local Ray or to a
cluster (``parallel.address``), failing fast when nothing listens there.
"""

import logging
import socket
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from typing import Any

import ray
from ray.util.placement_group import PlacementGroup, placement_group, remove_placement_group
from ray.util.scheduling_strategies import PlacementGroupSchedulingStrategy

log = logging.getLogger(__name__)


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


def start_actors(
    cls: type, args: Callable[[int], tuple], workers: int, cpus: float, **options: Any
) -> tuple[PlacementGroup, list[Any]]:
    """W Ray actors of ``cls`` (actor ``i`` built from ``args(i)``), CPUs reserved at once.

    ``options`` go to ``.options()`` of each actor (e.g. ``max_restarts``).
    """
    group = reserve(workers, cpus)
    actors = [
        ray.remote(cls)
        .options(
            num_cpus=cpus,
            scheduling_strategy=PlacementGroupSchedulingStrategy(group, i),
            **options,
        )
        .remote(*args(i))
        for i in range(workers)
    ]
    return group, actors


def stop_actors(group: PlacementGroup, actors: list[Any]) -> None:
    """Stop the actors of :func:`start_actors` and give their CPUs back."""
    for a in actors:
        ray.kill(a)
    remove_placement_group(group)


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
