"""Scaling of one training job over Ray arena workers: robot-steps/s with W = 1, 2, ...

Each measurement starts a pool of W workers with K copies each on a local Ray, waits
until they are up, then times :func:`~pipeline.agents.tabular.learn` (tabular
Q-learning, policy selection off) for about ``seconds``.
"""

import time

import ray

from pipeline.agents.tabular import QLearningConfig, Selector, learn
from pipeline.agents.tabular.ray_pool import RayPool
from pipeline.arena.discretise import Discretiser
from pipeline.config import load_group


def measure(arena: str, workers: int, copies: int, seconds: float, round_ticks: int) -> float:
    """Robot-steps/s of one job with ``workers`` Ray workers of ``copies`` copies each."""
    agent_spec = load_group("agent", "qlearning")
    disc = Discretiser.from_agent(agent_spec, len(load_group("robot", "default")["sensor_angles"]))
    parallel = {
        "workers": workers,
        "cpus_per_worker": 1,
        "ray_threads": 1,
        "max_restarts": 0,
        "round_timeout_s": 300,
        "round_ticks": round_ticks,
    }
    pool = RayPool(
        {**load_group("arena", arena), "copies": copies},
        load_group("robot", "default"),
        load_group("rf", "universal"),
        disc,
        0,
        parallel,
    )
    try:
        pool.node_ids()  # the workers are up
        steps = int(seconds * 25000 * workers)
        agent = QLearningConfig.from_dict(
            {**agent_spec, "total_steps": steps, "select_episodes": 0, "progress_every_s": 1e9}
        )
        t0 = time.perf_counter()
        result = learn(pool, disc, 3, agent, Selector(None, disc, []), round_ticks)
        return result.steps / (time.perf_counter() - t0)
    finally:
        pool.close()


def main(arena: str, workers: list[int], copies: int, seconds: float, round_ticks: int) -> None:
    """Measure each W on a local Ray with max(W) CPUs and print the table."""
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
    print("| W workers | robot-steps/s | x W=1 |\n|---|---|---|")
    for w, r in rates.items():
        print(f"| {w} | {r:,.0f} | {r / base:.2f}x |")
