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
  or, unset, ``os.cpu_count()``: the placement group that :func:`pipeline.core.parallel.reserve`
  asks the local Ray for. A cluster's CPUs are Ray's to count.
* **Time** (:func:`check_limits`): at most :data:`MAX_STEPS` robot-steps per collecting
  process, a week at the fastest rate measured (:data:`STEPS_PER_S`): ``agent.total_steps``
  (x the W workers, if any), and the greedy episodes of the evaluation and of the policy
  selection, counted as if every one ran to ``rf.max_steps``.
* **Memory** (:func:`check_memory` of :func:`train_needs`): what the config makes the job
  hold at once, against the memory available now (:func:`available_memory`). The sizes are
  measured on this machine's kind (below, and the agents' config classes:
  :meth:`~pipeline.agents.learner_config.LearnerConfig.needs`); the refused key is the one
  whose needs are largest, with the largest value that would fit where the need grows in
  proportion to it.

Imports nothing heavy: :func:`check_limits` runs in every stage, before the stage's work.
"""

import math
import os
import sys
from collections.abc import Iterable
from dataclasses import dataclass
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
#: Bytes of one PyBullet client, and of each body in it (measured: 32.5 MB for a client of
#: one copy; 8,000 copies of ``obstacles`` (8 bodies each) took 1,089 MB, of ``corridor``
#: (6) 479 MB, of ``open`` (1) 166 MB, so 9.3-16.6 kB a body).
CLIENT_BYTES = 33_000_000
BODY_BYTES = 20_000
#: A local Ray's own processes (GCS, raylet, dashboard, agents: 595 MB measured).
RAY_BYTES = 600_000_000
#: The MLflow tracker process (``python -m pipeline.tracking``: 242 MB measured).
TRACKER_BYTES = 300_000_000
#: One learning-curve point: a dict of 8-10 floats (550-650 B measured), kept with its
#: copies for the CSV and the tracker.
CURVE_POINT_BYTES = 1_000
#: One greedy episode of an evaluation: its start (24 B), outcome, return and length.
EPISODE_BYTES = 64
#: One recorded pose of a trajectory (a numpy array of 3 floats: 136 B).
POSE_BYTES = 140


@dataclass(frozen=True)
class Need:
    """Memory (bytes) the job needs for one thing, and the config key it grows with.

    ``per_unit``: bytes more per unit more of the key's value where the need grows linearly
    with it (then a refusal gives the largest value that fits), else 0; ``slopes``: the
    same for other keys it grows with, as ``(key, bytes per unit)`` pairs.
    """

    key: str
    value: Any
    nbytes: float
    what: str
    per_unit: float = 0.0
    slopes: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class JobShape:
    """What an agent's memory needs depend on besides its own config."""

    copies: int  # K, arena.copies
    n_sensors: int  # len(robot.sensor_angles)
    n_actions: int  # len(robot.actions)
    workers: int  # W Ray workers, parallel.workers (0: in-process)
    round_ticks: int  # parallel.round_ticks


def available_memory() -> int:
    """Bytes of memory a new job can use now: ``MemAvailable`` (Linux), else all of it."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def size(nbytes: float) -> str:
    """``1.6 TB``, ``22.3 GB``, ``410 MB``."""
    for unit, scale in (("TB", 1e12), ("GB", 1e9)):
        if nbytes >= scale:
            return f"{nbytes / scale:.1f} {unit}"
    return f"{nbytes / 1e6:.0f} MB"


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


def train_needs(cfg: DictConfig, config: Any) -> list[Need]:
    """The memory needs of training ``config`` (the agent's validated config) as ``cfg`` says.

    The processes (the job's, the tracker, a local Ray and its W workers, whose sizes the
    agent's config class gives), the PyBullet clients with their bodies (the job's arena,
    any arena of its own collector, one per Ray worker), the evaluation, and the agent's own
    (:meth:`~pipeline.agents.learner_config.LearnerConfig.needs`).
    """
    arena, parallel = cfg.arena, cfg.parallel
    workers, copies = int(parallel.workers), max(int(arena.copies), 1)  # 0: the arena refuses
    shape = JobShape(
        copies=copies,
        n_sensors=len(cfg.robot.sensor_angles),
        n_actions=len(cfg.robot.actions),
        workers=workers,
        round_ticks=int(parallel.round_ticks),
    )
    bodies = len(arena.cylinders) + len(arena.walls) + 1  # the obstacles and the robot
    clients = workers + 1 if workers else int(getattr(config, "LOCAL_ARENAS", 1))
    worker_bytes = getattr(config, "WORKER_BYTES", 0)
    tracking = bool(OmegaConf.select(cfg, "tracking.enabled"))
    record = min(int(cfg.eval.trajectories), int(cfg.eval.episodes))
    needs = [
        Need(
            "agent.name",
            config.name,
            getattr(config, "PROCESS_BYTES", 0) + (TRACKER_BYTES if tracking else 0),
            "the job's process" + (" and its MLflow tracker" if tracking else ""),
        ),
        Need(
            "parallel.workers",
            workers,
            workers * worker_bytes + (RAY_BYTES if workers else 0),
            f"a local Ray and its workers ({size(worker_bytes)} each)",
            worker_bytes,
        ),
        Need(
            "arena.copies",
            copies,
            clients * (CLIENT_BYTES + copies * bodies * BODY_BYTES),
            f"{clients} PyBullet client(s), {bodies} bodies a copy ({BODY_BYTES // 1000} kB each)",
            clients * bodies * BODY_BYTES,
            (("parallel.workers", CLIENT_BYTES + copies * bodies * BODY_BYTES),) if workers else (),
        ),
        Need(
            "eval.episodes",
            int(cfg.eval.episodes),
            int(cfg.eval.episodes) * EPISODE_BYTES,
            f"the greedy evaluation ({EPISODE_BYTES} B an episode)",
            EPISODE_BYTES,
        ),
        Need(
            "eval.trajectories",
            int(cfg.eval.trajectories),
            record * (int(cfg.rf.max_steps) + 1) * POSE_BYTES,
            f"the recorded trajectories (up to rf.max_steps poses of {POSE_BYTES} B each)",
            (int(cfg.rf.max_steps) + 1) * POSE_BYTES,
        ),
    ]
    if hasattr(config, "needs"):
        needs += config.needs(shape)
    return needs


def check_memory(needs: Iterable[Need], available: int | None = None) -> None:
    """Refuse needs beyond ``available`` bytes (default :func:`available_memory`).

    Names the key whose needs are largest; where they grow linearly with its value, the
    largest value that fits (the others as they are).
    """
    needs = list(needs)
    available = available_memory() if available is None else available
    total = sum(n.nbytes for n in needs)
    if total <= available:
        return
    by_key: dict[str, list[Need]] = {}
    for n in needs:
        by_key.setdefault(n.key, []).append(n)
    key, group = max(by_key.items(), key=lambda item: sum(n.nbytes for n in item[1]))
    mine, slope = sum(n.nbytes for n in group), sum(n.per_unit for n in group)
    slope += sum(per_unit for n in needs for other, per_unit in n.slopes if other == key)
    what = "; ".join(n.what for n in group)
    value = group[0].value
    tail = (
        f"{what} would need {size(mine)}, and the job {size(total)} in all, but "
        f"{size(available)} of memory are available"
    )
    bound = math.floor(value + (available - total) / slope) if slope else 0
    if bound >= 1:
        raise ValueError(f"{key} must be <= {bound} on this machine now, got {value}: {tail}")
    raise ValueError(f"{key}={value}: {tail}")
