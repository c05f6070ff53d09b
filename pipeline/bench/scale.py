"""Scaling of one training job over Ray arena workers: robot-steps/s with W = 1, 2, ...

First the in-process learner (``parallel.workers=0``: one collector of K copies, PyBullet's
ray batch on one thread, online updates), the baseline; then for each W a pool of W workers
with K copies each on a local Ray: the workers are started and up before the clock starts.
Each times :func:`~pipeline.agents.tabular.learn` (tabular Q-learning, policy selection
off) for about ``seconds``; the table gives each rate as a ratio to the in-process one and
to W=1.
"""

import time

import numpy as np
import ray

from pipeline.agents.tabular import Collector, LocalSource, QLearningConfig, TableSelector, learn
from pipeline.agents.tabular.ray_source import RaySource
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import make_arena_batch
from pipeline.core.config import load_group


def _time(pool: object, disc: Discretiser, steps: int, round_ticks: int) -> float:
    """Robot-steps/s of :func:`learn` over ``pool`` for a budget of ``steps``."""
    spec = load_group("agent", "qlearning")
    agent = QLearningConfig.from_dict(
        {**spec, "total_steps": steps, "select_episodes": 0, "progress_every_s": 1e9}
    )
    t0 = time.perf_counter()
    result = learn(pool, disc, 3, agent, TableSelector(None, disc, []), round_ticks)
    return result.steps / (time.perf_counter() - t0)


def _disc() -> Discretiser:
    n_sensors = len(load_group("robot", "default")["sensor_angles"])
    return Discretiser.from_agent(load_group("agent", "qlearning"), n_sensors)


def measure_local(arena: str, copies: int, seconds: float) -> float:
    """Robot-steps/s of the in-process learner (``parallel.workers=0``) with ``copies``."""
    batch = make_arena_batch(
        {**load_group("arena", arena), "copies": copies},
        robot=load_group("robot", "default"),
        rf=load_group("rf", "universal"),
        num_threads=1,
    )
    try:
        pool = LocalSource(Collector(batch, _disc(), np.random.default_rng(0)))
        return _time(pool, _disc(), int(seconds * 25000), 1)
    finally:
        batch.close()


def measure(arena: str, workers: int, copies: int, seconds: float, round_ticks: int) -> float:
    """Robot-steps/s of one job with ``workers`` Ray workers of ``copies`` copies each."""
    disc = _disc()
    parallel = {
        "workers": workers,
        "cpus_per_worker": 1,
        "ray_threads": 1,
        "max_restarts": 0,
        "round_timeout_s": 300,
        "round_ticks": round_ticks,
    }
    pool = RaySource(
        {**load_group("arena", arena), "copies": copies},
        load_group("robot", "default"),
        load_group("rf", "universal"),
        disc,
        0,
        parallel,
    )
    try:
        pool.node_ids()  # the workers are up
        return _time(pool, disc, int(seconds * 25000 * workers), round_ticks)
    finally:
        pool.close()


def main(arena: str, workers: list[int], copies: int, seconds: float, round_ticks: int) -> None:
    """Measure in-process, then each W on a local Ray with max(W) CPUs; print the table."""
    local = measure_local(arena, copies, seconds)
    print(f"  in-process: {local:,.0f} robot-steps/s", flush=True)
    ray.init(num_cpus=max(workers), include_dashboard=False, log_to_driver=False)
    try:
        rates = {}
        for w in workers:
            rates[w] = measure(arena, w, copies, seconds, round_ticks)
            print(f"  W={w}: {rates[w]:,.0f} robot-steps/s", flush=True)
    finally:
        ray.shutdown()
    base = rates[workers[0]]
    print(f"\narena {arena}, K={copies} copies per worker, {round_ticks} ticks per round\n")
    print(f"| W workers | robot-steps/s | x in-process | x W={workers[0]} |\n|---|---|---|---|")
    print(f"| in-process | {local:,.0f} | 1.00x | – |")
    for w, r in rates.items():
        print(f"| {w} | {r:,.0f} | {r / local:.2f}x | {r / base:.2f}x |")
