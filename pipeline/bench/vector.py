"""The Gymnasium vector env against Gymnasium's own vectorisers: ``bench vector``.

``python -m pipeline.bench vector [--arena A] [--copies K] [--async-envs N] [--seconds S]``

Three ways to step K copies of an arena through the Gymnasium vector API, in one run:
``vector``, the :class:`~pipeline.arena.vector_env.ArenaVectorEnv` (K copies in one
PyBullet world, ``vectorization_mode="vector_entry_point"``); ``sync``, a
``SyncVectorEnv`` of K single envs (a PyBullet client each, stepped one after the other in
this process); ``async``, an ``AsyncVectorEnv`` of single envs, one process each. All
three autoreset in the same step, take random actions and cast PyBullet's ray batches on
one thread. All three are built, reset and stepped a few ticks before any clock starts;
then each is stepped for ``seconds / SLICES`` in turn, ``SLICES`` times, so that a change
in the machine's load falls on every variant alike. The table gives robot-steps/s (all
steps over all slices' time) and the vector env's ratio to each. ``--async-envs`` gives
the async variant fewer single envs (and processes) than K: its rate is still
robot-steps/s, of fewer copies.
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
#: Each variant's time is split into this many slices, taken in turn.
SLICES = 3


def make(arena: str, mode: str, copies: int) -> gym.vector.VectorEnv:
    """One variant of :data:`MODES`, reset and warmed up."""
    envs = gym.make_vec(env_id(arena), num_envs=copies, num_threads=1, **MODES[mode])
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(WARMUP_TICKS):
        envs.step(rng.integers(0, envs.single_action_space.n, copies))
    return envs


def run(envs: gym.vector.VectorEnv, seconds: float, rng: np.random.Generator) -> tuple[int, float]:
    """Random actions on ``envs`` for about ``seconds``: ``(robot-steps, wall seconds)``."""
    k, n = envs.num_envs, envs.single_action_space.n
    ticks, t0 = 0, time.perf_counter()
    while (wall := time.perf_counter() - t0) < seconds:
        envs.step(rng.integers(0, n, k))
        ticks += 1
    return ticks * k, wall


def measure(arena: str, copies: dict[str, int], seconds: float) -> dict[str, float]:
    """Robot-steps/s of every variant, ``copies[mode]`` copies each, in interleaved slices."""
    envs = {mode: make(arena, mode, k) for mode, k in copies.items()}
    done = dict.fromkeys(envs, (0, 0.0))
    rng = np.random.default_rng(1)
    try:
        for _ in range(SLICES):
            for mode, env in envs.items():
                steps, wall = run(env, seconds / SLICES, rng)
                done[mode] = (done[mode][0] + steps, done[mode][1] + wall)
    finally:
        for env in envs.values():
            env.close()
    return {mode: steps / wall for mode, (steps, wall) in done.items()}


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
    rates = measure(arena, counts, seconds)
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"arena {arena}, random actions, ray threads 1, {SLICES} slices of each variant")
    print(f"load average {load}\n")
    print(report(rates, counts))
