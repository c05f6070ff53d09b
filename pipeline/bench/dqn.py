"""DQN throughput: env frames/s collected and gradient steps/s, with W collection workers.

For each W (0: the in-process TorchRL ``Collector``; W >= 1: W Ray :class:`DQNWorker`
actors on a local Ray with max(W) + 1 CPUs) two measurements of about ``seconds`` each:

* **collect**: frames/s of collection alone (the default acting policy, no learning);
* **train**: the real training loop of the default ``conf/agent/dqn.yaml`` (policy
  selection and checkpoints off, budget sized to the time, after start-up and warm-up):
  its frames/s over the whole loop and its gradient steps/s while learning (batch 256,
  Adam, soft target update). With Ray workers collection overlaps learning.
"""

import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import ray
import torch

from pipeline.agents.dqn.config import DQNConfig
from pipeline.agents.dqn.loop import (
    KEYS,
    LocalSource,
    LoopState,
    NetSelector,
    grad_step,
    learn,
)
from pipeline.agents.dqn.model import make_learner
from pipeline.agents.learning import Curve
from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.torchrl_env import ArenaTorchEnv
from pipeline.core.config import load_group


def _source(workers: int, specs: dict[str, Any], cfg: DQNConfig, learner: Any) -> Any:
    if workers == 0:
        env = ArenaTorchEnv(make_arena_batch(specs["arena"], robot=specs["robot"], num_threads=1))
        return LocalSource(env, learner, cfg)
    from pipeline.agents.dqn.ray_source import RaySource

    return RaySource(specs, cfg, [0, 0], _parallel(workers))


def _parallel(workers: int) -> dict[str, Any]:
    return {"workers": workers, "cpus_per_worker": 1, "ray_threads": 1, "round_timeout_s": 300}


def collect_rate(workers: int, specs: dict[str, Any], cfg: DQNConfig, seconds: float) -> float:
    """Frames/s of collection alone with ``workers`` workers (0: in-process)."""
    learner = make_learner(11, 3, cfg)
    source = _source(workers, specs, cfg, learner)
    try:
        source.next(learner)  # workers up, first batch
        frames, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            frames += source.next(learner).numel()
        return frames / (time.perf_counter() - t0)
    finally:
        source.close()


def train_rates(
    workers: int, specs: dict[str, Any], cfg: DQNConfig, seconds: float, guess: float
) -> tuple[float, float]:
    """(frames/s, gradient steps/s) of the real training loop for about ``seconds``.

    The workers are started and the replay buffer filled to ``buffer.warmup_frames``
    before the clock starts; the budget is sized from ``guess`` (frames/s of collection)
    and the time of 20 gradient steps.
    """
    learner = make_learner(11, 3, cfg)
    source = _source(workers, specs, cfg, learner)
    try:
        warm = 0
        while warm < cfg.buffer.warmup_frames:
            data = source.next(learner)
            learner.buffer.extend(data.select(*KEYS).reshape(-1))
            warm += data.numel()
        t0 = time.perf_counter()
        for _ in range(20):
            grad_step(learner, cfg)
        grad_s = (time.perf_counter() - t0) / 20
        guess = 1 / (1 / guess + grad_s / cfg.collector.frames_per_grad_step)
        budget = warm + int(seconds * guess)
        checkpoint = replace(cfg.checkpoint, every_steps=0)
        cfg = replace(cfg, total_steps=budget, select_episodes=0, checkpoint=checkpoint)
        state = LoopState(frames=warm)
        curve = Curve(cfg, budget)  # type: ignore[arg-type]
        with tempfile.TemporaryDirectory() as out:
            selector = NetSelector(None, learner.net, np.zeros((0, 3)))
            result = learn(source, learner, cfg, selector, Path(out), state, curve, {})
    finally:
        source.close()
    return (result.steps - warm) / result.wall_s, result.grad_steps / max(result.learn_s, 1e-9)


def main(arena: str, workers: list[int], seconds: float) -> None:
    """Measure each W and print the table."""
    specs = {
        "arena": load_group("arena", arena),
        "robot": load_group("robot", "default"),
        "rf": load_group("rf", "universal"),
    }
    cfg = replace(DQNConfig.from_dict(load_group("agent", "dqn")), progress_every_s=1e9)
    torch.set_num_threads(cfg.torch_threads)  # as the train stage
    rows = []
    if max(workers) > 0:
        ray.init(num_cpus=max(workers) + 1, include_dashboard=False, log_to_driver=False)
    try:
        for w in workers:
            collect = collect_rate(w, specs, cfg, seconds)
            frames, grads = train_rates(w, specs, cfg, seconds, guess=collect)
            rows.append((w, collect, frames, grads))
            print(
                f"  W={w}: collect {collect:,.0f} frames/s, train {frames:,.0f} frames/s, "
                f"{grads:,.0f} grad steps/s",
                flush=True,
            )
    finally:
        if ray.is_initialized():
            ray.shutdown()
    base = rows[0]
    first = "in-process" if base[0] == 0 else f"W={base[0]}"
    k = specs["arena"]["copies"]
    print(
        f"\narena {arena}, K={k} copies per worker, {cfg.collector.ticks_per_batch} ticks per "
        f"batch, 1 gradient step (batch {cfg.buffer.batch_size}) per "
        f"{cfg.collector.frames_per_grad_step} frames\n"
    )
    print(
        f"| W workers | collect frames/s | x {first} | train frames/s | x {first} "
        "| grad steps/s |\n"
        "|---|---|---|---|---|---|"
    )
    for w, collect, frames, grads in rows:
        print(
            f"| {w or 'in-process'} | {collect:,.0f} | {collect / base[1]:.2f}x | {frames:,.0f} "
            f"| {frames / base[2]:.2f}x | {grads:,.0f} |"
        )
