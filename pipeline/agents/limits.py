"""The bounds of a training job on this machine, checked before any work.

Each is refused with one line that names the key, its bound and why:

* **PyBullet's ray batch** (:func:`check_limits`). A tick casts the sensor rays of all K
  copies in one ``rayTestBatch``, which answers at most :data:`RAY_BATCH` rays and fails
  past that, at whatever moment of the run that first happens: so ``arena.copies x
  len(robot.sensor_angles) <= 16,383`` (1,820 copies of the default robot). Culling casts
  fewer, but how many depends on where the robots are; an arena without obstacles casts
  none for :data:`~pipeline.arena.core.CULL_MIN_ROBOTS` copies or more, so it is not bound.
* **The CPUs of a local Ray** (:func:`check_limits`; ``parallel.address`` unset, not in a
  Ray task): ``parallel.workers x parallel.cpus_per_worker`` must fit ``parallel.num_cpus``
  or, unset, ``os.cpu_count()``: the placement group that :func:`pipeline.parallel.reserve`
  asks the local Ray for. A cluster's CPUs are Ray's to count.
* **Time** (:func:`check_limits`): at most :data:`MAX_STEPS` robot-steps per collecting
  process, a week at the fastest rate measured (:data:`STEPS_PER_S`): ``agent.total_steps``
  (x the W workers, if any), and the greedy episodes of the evaluation and of the policy
  selection, counted as if every one ran to ``rf.max_steps``.

Imports nothing heavy: :func:`check_limits` runs in every stage, before the stage's work.
"""

import math
import os
import sys
from typing import Any

from omegaconf import DictConfig, OmegaConf

#: The largest ray batch PyBullet answers in full: ``pybullet.MAX_RAY_INTERSECTION_BATCH_SIZE``
#: (16,384) less one, as a batch of 16,384 rays returns 16,383 results (measured) and a
#: larger one is an error.
RAY_BATCH = 16383
#: Robot-steps per second of the fastest training measured in one collecting process
#: (docs/benchmarks.md: K = 64 Q-learning up to 47,638; DQN collection up to 26,614 frames/s).
STEPS_PER_S = 50_000
#: A week.
WEEK_S = 7 * 24 * 3600
#: Robot-steps one collecting process may be asked for: a week at :data:`STEPS_PER_S`
#: (30,240,000,000; the study's budgets are 1,000,000 and 300,000).
MAX_STEPS = STEPS_PER_S * WEEK_S


def _in_ray() -> bool:
    """Whether this process is connected to Ray already (a job of Hydra's Ray launcher)."""
    ray = sys.modules.get("ray")
    return ray is not None and bool(ray.is_initialized())


def _check_rays(cfg: DictConfig) -> None:
    arena = OmegaConf.select(cfg, "arena")
    angles = OmegaConf.select(cfg, "robot.sensor_angles")
    key = "arena.copies" if arena is not None else "copies"
    copies = OmegaConf.select(cfg, key)
    if copies is None or angles is None or not len(angles):
        return
    if arena is not None and not (arena.get("cylinders") or arena.get("walls")):
        return  # nothing to hit: the rays of 32 or more copies are all culled
    bound = RAY_BATCH // len(angles)
    if copies > bound:
        raise ValueError(
            f"{key} must be <= {bound} with {len(angles)} sensors (robot.sensor_angles), got "
            f"{copies}: a tick casts copies x sensors rays in one PyBullet batch, which takes "
            f"at most {RAY_BATCH}"
        )


def _check_cpus(parallel: Any) -> None:
    workers, cpus_each = int(parallel.workers), float(parallel.cpus_per_worker)
    if workers == 0 or parallel.address is not None or _in_ray():
        return  # in-process, or a cluster's (or the Ray launcher's) CPUs: Ray counts them
    cpus = parallel.num_cpus if parallel.num_cpus is not None else os.cpu_count() or 1
    if workers * cpus_each > cpus:
        source = "parallel.num_cpus" if parallel.num_cpus is not None else "os.cpu_count()"
        raise ValueError(
            f"parallel.workers must be <= {math.floor(cpus / cpus_each)} with a local Ray of "
            f"{cpus} CPUs ({source}) at parallel.cpus_per_worker={cpus_each:g}, got {workers}: "
            "Ray would reserve them all at once; give parallel.address of a cluster for more"
        )


def _check_steps(cfg: DictConfig, workers: int) -> None:
    why = f"a week at {STEPS_PER_S:,} robot-steps/s, the fastest training measured"
    total = OmegaConf.select(cfg, "agent.total_steps")
    if isinstance(total, int) and total > MAX_STEPS * max(workers, 1):
        processes = f"x {workers} workers" if workers else "in one process"
        raise ValueError(
            f"agent.total_steps must be <= {MAX_STEPS * max(workers, 1)} ({why}, {processes}), "
            f"got {total}"
        )
    max_steps = OmegaConf.select(cfg, "rf.max_steps")
    if not isinstance(max_steps, int) or max_steps < 1:
        return
    episodes = OmegaConf.select(cfg, "eval.episodes")
    if isinstance(episodes, int) and episodes * max_steps > MAX_STEPS:
        raise ValueError(
            f"eval.episodes must be <= {MAX_STEPS // max_steps} with rf.max_steps={max_steps} "
            f"(greedy episodes of up to {max_steps} steps, {why}), got {episodes}"
        )
    every = OmegaConf.select(cfg, "agent.select_every_steps")
    select = OmegaConf.select(cfg, "agent.select_episodes")
    copies = OmegaConf.select(cfg, "arena.copies") or OmegaConf.select(cfg, "copies") or 1
    if isinstance(total, int) and isinstance(every, int) and isinstance(select, int) and select:
        selections = total // max(every, copies * max(workers, 1), 1) + 1
        if selections * select * max_steps > MAX_STEPS:
            raise ValueError(
                f"agent.select_episodes must be <= {MAX_STEPS // (selections * max_steps)} with "
                f"{selections} policy selections (agent.total_steps / agent.select_every_steps)"
                f" of episodes of up to rf.max_steps={max_steps} steps ({why}), got {select}"
            )


def check_limits(cfg: DictConfig) -> None:
    """Refuse, before any work, what PyBullet, a local Ray or a week could not do.

    See the module docstring; keys a stage's config does not have are not checked.
    """
    _check_rays(cfg)
    parallel = OmegaConf.select(cfg, "parallel")
    if parallel is not None:
        _check_cpus(parallel)
    _check_steps(cfg, int(parallel.workers) if parallel is not None else 0)
