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
steps over all slices' wall time) and the vector env's ratio to each, and the same per
CPU second (this process's, and the async workers'): on a busy machine a variant of 64
processes wins a larger share of the CPUs than one process does, and the CPU rate is
what each way of stepping costs, whatever share it got. ``--async-envs`` gives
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


def cpu_seconds(envs: gym.vector.VectorEnv) -> float:
    """CPU seconds so far of this process and of the vector env's worker processes (if any)."""
    ticks = os.sysconf("SC_CLK_TCK")
    total = time.process_time()
    for process in getattr(envs, "processes", ()):
        with open(f"/proc/{process.pid}/stat") as f:  # utime and stime, in clock ticks
            fields = f.read().rsplit(")", 1)[1].split()
        total += (int(fields[11]) + int(fields[12])) / ticks
    return total


def run(envs: gym.vector.VectorEnv, seconds: float, rng: np.random.Generator) -> np.ndarray:
    """Random actions on ``envs`` for about ``seconds``: robot-steps, wall and CPU seconds."""
    k, n = envs.num_envs, envs.single_action_space.n
    ticks, t0, cpu0 = 0, time.perf_counter(), cpu_seconds(envs)
    while (wall := time.perf_counter() - t0) < seconds:
        envs.step(rng.integers(0, n, k))
        ticks += 1
    return np.array([ticks * k, wall, cpu_seconds(envs) - cpu0])


def measure(arena: str, copies: dict[str, int], seconds: float) -> dict[str, np.ndarray]:
    """Robot-steps, wall and CPU seconds of each variant (``copies[mode]`` copies), all slices."""
    envs = {mode: make(arena, mode, k) for mode, k in copies.items()}
    done = {mode: np.zeros(3) for mode in envs}
    rng = np.random.default_rng(1)
    try:
        for _ in range(SLICES):
            for mode, env in envs.items():
                done[mode] += run(env, seconds / SLICES, rng)
    finally:
        for env in envs.values():
            env.close()
    return done


def report(done: dict[str, np.ndarray], copies: dict[str, int]) -> str:
    """A Markdown table: robot-steps per wall and per CPU second, the vector env's ratios."""
    wall = {mode: steps / w for mode, (steps, w, _) in done.items()}
    cpu = {mode: steps / c for mode, (steps, _, c) in done.items()}
    lines = [
        "| variant | copies | robot-steps/s | vector env x "
        "| robot-steps per CPU s | vector env x |",
        "|---|---|---|---|---|---|",
    ]
    for mode in done:
        lines.append(
            f"| {mode} | {copies[mode]} | {wall[mode]:,.0f} | {wall['vector'] / wall[mode]:.2f}x "
            f"| {cpu[mode]:,.0f} | {cpu['vector'] / cpu[mode]:.2f}x |"
        )
    return "\n".join(lines)


def main(arena: str, copies: int, async_envs: int, seconds: float) -> None:
    """Measure the three variants and print the table, with the machine's load."""
    counts = {"vector": copies, "sync": copies, "async": async_envs}
    done = measure(arena, counts, seconds)
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"arena {arena}, random actions, ray threads 1, {SLICES} slices of each variant")
    print(f"load average {load}\n")
    print(report(done, counts))
