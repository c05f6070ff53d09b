"""Simulator throughput: robot-steps/s of the batched core for several K.

For each K the benchmark runs random actions and then tabular Q-learning (the real
learner, policy selection off) for about ``seconds`` each, and splits the wall time into
PyBullet calls (placing bodies, contact queries, the ray batch) and everything else
(our numpy and Python); the PyBullet calls alone give the floor (the robot-steps/s if
nothing else took time) and the ratio to it. Q-learning runs once more with culling off
(every ray cast, every robot queried; see :mod:`pipeline.arena.core`) for
K >= ``CULL_MIN_ROBOTS``, and the speed-up of culling is printed.
"""

import time
from dataclasses import dataclass

import numpy as np

from pipeline.agents.tabular import QLearningConfig, train_qlearning
from pipeline.arena.core import CULL_MIN_ROBOTS
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.core.config import load_group


@dataclass
class SimResult:
    """One measured configuration."""

    k: int
    mode: str
    steps: int
    wall_s: float
    timings: dict[str, float]

    @property
    def steps_per_s(self) -> float:
        """Robot-steps per second."""
        return self.steps / self.wall_s

    @property
    def floor_steps_per_s(self) -> float:
        """Robot-steps per second if only the PyBullet calls of these ticks took time."""
        return self.steps / sum(self.timings.values())

    @property
    def pybullet_share(self) -> float:
        """Fraction of the wall time spent inside PyBullet calls."""
        return sum(self.timings.values()) / self.wall_s


def _ticks(k: int, seconds: float, rate_guess: float) -> int:
    return max(20, int(seconds * rate_guess / k))


def run_random(batch: ArenaBatch, ticks: int, rng: np.random.Generator) -> int:
    """Random actions for ``ticks`` ticks (episodes restart as they end); robot-steps done."""
    k = batch.copies
    batch.reset(np.arange(k), batch.sample_starts(rng, k))
    for _ in range(ticks):
        out = batch.step(rng.integers(0, batch.robot.n_actions, k))
        done = np.flatnonzero(out.terminated | out.truncated)
        if len(done):
            batch.reset(done, batch.sample_starts(rng, len(done)))
    return ticks * k


def run_qlearning(batch: ArenaBatch, ticks: int, rng: np.random.Generator) -> int:
    """The tabular learner for ``ticks`` ticks; robot-steps done."""
    agent = {
        **load_group("agent", "qlearning"),
        "total_steps": ticks * batch.copies,
        "select_episodes": 0,
        "progress_every_s": 1e9,
    }
    disc = Discretiser.from_agent(agent, batch.robot.n_sensors)
    return train_qlearning(batch, disc, QLearningConfig.from_dict(agent), rng).steps


NO_CULL = "qlearning, no culling"
#: The measured modes: what runs, and whether the core culls.
MODES = {
    "random": (run_random, True),
    "qlearning": (run_qlearning, True),
    NO_CULL: (run_qlearning, False),
}


def measure(arena: str, k: int, mode: str, seconds: float, num_threads: int) -> SimResult:
    """Build a K-copy batch and time one of :data:`MODES` on it."""
    batch = make_arena_batch(arena, copies=k, num_threads=num_threads)
    rng = np.random.default_rng(0)
    run, batch.core.cull = MODES[mode]
    run(batch, 5, rng)  # warm-up
    batch.core.timings = dict.fromkeys(batch.core.timings, 0.0)
    t0 = time.perf_counter()
    steps = run(batch, _ticks(k, seconds, 30000 if k > 1 else 5000), rng)
    wall = time.perf_counter() - t0
    result = SimResult(k, mode, steps, wall, dict(batch.core.timings))
    batch.close()
    return result


def report(results: list[SimResult]) -> str:
    """A Markdown table: steps/s, ratio to K=1 of the same mode, and the time split."""
    base = {r.mode: r.steps_per_s for r in results if r.k == 1}
    lines = [
        "| K | mode | robot-steps/s | x K=1 | PyBullet share (move / collision / rays) "
        "| own Python+numpy | PyBullet floor, robot-steps/s | x floor |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        split = " / ".join(
            f"{r.timings[key] / r.wall_s:.0%}" for key in ("move", "collision", "rays")
        )
        mode = "qlearning" if r.mode == NO_CULL else r.mode  # the same learner at K=1
        ratio = f"{r.steps_per_s / base[mode]:.1f}x" if mode in base else "–"
        lines.append(
            f"| {r.k} | {r.mode} | {r.steps_per_s:,.0f} | {ratio} | "
            f"{r.pybullet_share:.0%} ({split}) | {1 - r.pybullet_share:.0%} | "
            f"{r.floor_steps_per_s:,.0f} | {r.steps_per_s / r.floor_steps_per_s:.2f}x |"
        )
    culled = {r.k: r.steps_per_s for r in results if r.mode == "qlearning"}
    lines.append("")
    lines += [
        f"culling speeds Q-learning at K={r.k} up {culled[r.k] / r.steps_per_s:.2f}x"
        for r in results
        if r.mode == NO_CULL and r.k in culled
    ]
    return "\n".join(lines)


def main(arena: str, ks: list[int], seconds: float, num_threads: int) -> None:
    """Measure every K in every mode and print the table.

    Below ``CULL_MIN_ROBOTS`` copies the core never culls: no second Q-learning run there.
    """
    results = []
    for k in ks:
        for mode in MODES:
            if mode == NO_CULL and k < CULL_MIN_ROBOTS:
                continue
            r = measure(arena, k, mode, seconds, num_threads)
            print(f"  K={k:<4d} {mode:<21s} {r.steps_per_s:>9,.0f} robot-steps/s", flush=True)
            results.append(r)
    print(f"\narena {arena}, ray threads {num_threads} (0 = all cores)\n")
    print(report(results))
