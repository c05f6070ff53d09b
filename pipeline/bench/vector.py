"""The Gymnasium vector env against Gymnasium's own vectorisers: ``bench vector``.

``python -m pipeline.bench vector [--arena A] [--copies K] [--async-envs N] [--seconds S]``

Three ways to step K copies of an arena through the Gymnasium vector API, in one run:
``vector``, the :class:`~pipeline.arena.vector_env.ArenaVectorEnv` (K copies in one
PyBullet world, ``vectorization_mode="vector_entry_point"``); ``sync``, a
``SyncVectorEnv`` of K single envs (a PyBullet client each, stepped one after the other in
this process); ``async``, an ``AsyncVectorEnv`` of single envs, one process each. All
three autoreset in the same step, take random actions and cast PyBullet's ray batches on
one thread. Each is built, reset and stepped a few ticks before its clock starts, then
stepped for about ``seconds``; the table gives robot-steps/s and the vector env's ratio to
each. ``--async-envs`` gives the async variant fewer single envs (and processes) than K:
its rate is still robot-steps/s, of fewer copies.
"""

import os
import time

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from pipeline.arena.registration import env_id

#: The variants: ``gym.make_vec`` arguments of each (``num_envs`` apart).
MODES = {
    "vector": {"vectorization_mode": "vector_entry_point"},
    "sync": {
        "vectorization_mode": "sync",
        "vector_kwargs": {"autoreset_mode": AutoresetMode.SAME_STEP},
    },
    "async": {
        "vectorization_mode": "async",
        "vector_kwargs": {"autoreset_mode": AutoresetMode.SAME_STEP},
    },
}
WARMUP_TICKS = 5


def steps_per_s(envs: gym.vector.VectorEnv, seconds: float, rng: np.random.Generator) -> float:
    """Robot-steps/s of random actions on ``envs`` for about ``seconds`` (after a warm-up)."""
    envs.reset(seed=0)
    k, n = envs.num_envs, envs.single_action_space.n
    for _ in range(WARMUP_TICKS):
        envs.step(rng.integers(0, n, k))
    ticks, t0 = 0, time.perf_counter()
    while (wall := time.perf_counter() - t0) < seconds:
        envs.step(rng.integers(0, n, k))
        ticks += 1
    return ticks * k / wall


def measure(arena: str, mode: str, copies: int, seconds: float) -> float:
    """Robot-steps/s of one variant of :data:`MODES` with ``copies`` copies."""
    envs = gym.make_vec(env_id(arena), num_envs=copies, num_threads=1, **MODES[mode])
    try:
        return steps_per_s(envs, seconds, np.random.default_rng(0))
    finally:
        envs.close()


def report(rates: dict[str, float], copies: dict[str, int]) -> str:
    """A Markdown table: copies, robot-steps/s, and the vector env's ratio to each variant."""
    lines = ["| variant | copies | robot-steps/s | vector env x |", "|---|---|---|---|"]
    for mode, rate in rates.items():
        ratio = rates["vector"] / rate
        lines.append(f"| {mode} | {copies[mode]} | {rate:,.0f} | {ratio:.2f}x |")
    return "\n".join(lines)


def main(arena: str, copies: int, async_envs: int, seconds: float) -> None:
    """Measure the three variants and print the table, with the machine's load."""
    counts = {"vector": copies, "sync": copies, "async": async_envs}
    rates = {}
    for mode, k in counts.items():
        rates[mode] = measure(arena, mode, k, seconds)
        print(f"  {mode:<7s} {k:>4d} copies {rates[mode]:>9,.0f} robot-steps/s", flush=True)
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"\narena {arena}, random actions, ray threads 1, load average {load}\n")
    print(report(rates, counts))
