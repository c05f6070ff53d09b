"""The stage runs of each factor: plans (pure) and the runner.

A plan is a list of *waves*; the jobs of a wave run side by side (``jobs`` at a time), a
wave after the one before it. Each job is one ``python -m pipeline.stages.<stage>`` into
its own ``out_dir`` in the study's layout (:mod:`pipeline.core.paths`) under the factor's
root, so the verify outputs of a factor read like the study's. A job whose ``out_dir``
already holds its outputs is not run again (delete the directory to redo it).
"""

import logging
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from pipeline.core import paths
from pipeline.factors.settings import FactorsSettings

log = logging.getLogger(__name__)

#: The file a finished job of each stage has written last.
DONE = {
    "train": "metrics.json",
    "extract": "metrics.json",
    "retrain": "metrics.json",
    "verify": "verify.json",
    "score": "score.json",
}
#: Where a seed's artefacts of one stage are: seed -> root directory.
Where = Callable[[int], Path]


@dataclass(frozen=True)
class Job:
    """One stage run: ``python -m pipeline.stages.<stage> <args> out_dir=<out_dir>``.

    ``module``: another module to run instead (a command with its own jobs, such as
    ``pipeline.hierarchy``); ``stage`` then only names the kind of job.
    """

    stage: str
    args: tuple[str, ...]
    out_dir: Path
    module: str = ""

    def command(self) -> list[str]:
        """The command line."""
        return [
            sys.executable,
            "-m",
            self.module or f"pipeline.stages.{self.stage}",
            *self.args,
            f"out_dir={self.out_dir}",
        ]

    def done(self) -> bool:
        """Whether ``out_dir`` holds the stage's outputs already."""
        return (self.out_dir / DONE.get(self.stage, "metrics.json")).is_file()


def floors(seeds: Sequence[int]) -> dict[int, int]:
    """Each unit's floor seed: the next seed of the list (the last one's: the first)."""
    return {s: seeds[(i + 1) % len(seeds)] for i, s in enumerate(seeds)}


def _base(s: FactorsSettings, arena: str, agent: str, seed: int) -> list[str]:
    return [
        f"arena={arena}",
        f"agent={agent}",
        f"seed={seed}",
        f"experiment={s.experiment}",
        *s.stage_args,
    ]


def train_jobs(
    s: FactorsSettings, root: Path, agent: str, seeds: Sequence[int], extra: Sequence[str] = ()
) -> list[Job]:
    """Train ``agent`` for every arena x seed into ``root``."""
    return [
        Job("train", (*_base(s, a, agent, seed), *extra), paths.train_dir(a, agent, seed, root))
        for a in s.arenas
        for seed in seeds
    ]


def extract_jobs(
    s: FactorsSettings,
    trained: Where,
    root: Path,
    agent: str,
    seeds: Sequence[int],
    extra: Sequence[str] = (),
) -> list[Job]:
    """Extract the skill RF of every arena x seed (pi_M from ``trained``) into ``root``."""
    return [
        Job(
            "extract",
            (
                *_base(s, a, agent, seed),
                f"skill={s.skill}",
                f"train_dir={paths.train_dir(a, agent, seed, trained(seed))}",
                *extra,
            ),
            paths.extract_dir(a, agent, s.skill, seed, root),
        )
        for a in s.arenas
        for seed in seeds
    ]


def retrain_jobs(
    s: FactorsSettings,
    extracted: Where,
    root: Path,
    agent: str,
    seeds: Sequence[int],
    rules: Sequence[str],
    extra: Sequence[str] = (),
) -> list[Job]:
    """Retrain pi_M' for every arena x seed x rule (R' from ``extracted``) into ``root``."""
    return [
        Job(
            "retrain",
            (
                *_base(s, a, agent, seed),
                f"skill={s.skill}",
                f"rule={rule}",
                f"extract_dir={paths.extract_dir(a, agent, s.skill, seed, extracted(seed))}",
                *extra,
            ),
            paths.retrain_dir(a, agent, s.skill, rule, seed, root),
        )
        for a in s.arenas
        for seed in seeds
        for rule in rules
    ]


def verify_jobs(
    s: FactorsSettings,
    inputs: tuple[Where, Where, Path],
    root: Path,
    agent: str,
    seeds: Sequence[int],
    rules: Sequence[str],
    extra: Sequence[str] = (),
) -> list[Job]:
    """Verify every arena x seed on ``rules``; ``inputs``: where pi_M, R' and pi_M' are.

    Each unit's floor is pi_M of the next seed of ``seeds`` (:func:`floors`).
    """
    trained, extracted, retrained = inputs
    jobs = []
    for a in s.arenas:
        for seed, floor in floors(seeds).items():
            dirs = ", ".join(
                f"{rule}: '{paths.retrain_dir(a, agent, s.skill, rule, seed, retrained)}'"
                for rule in rules
            )
            args = (
                *_base(s, a, agent, seed),
                f"skill={s.skill}",
                f"train_dir={paths.train_dir(a, agent, seed, trained(seed))}",
                f"extract_dir={paths.extract_dir(a, agent, s.skill, seed, extracted(seed))}",
                "~retrain_dirs",  # replaced, not merged into the default rules
                f"+retrain_dirs={{{dirs}}}",
                f"reference_train_dir={paths.train_dir(a, agent, floor, trained(floor))}",
                f"reference_seed={floor}",
                *extra,
            )
            jobs.append(Job("verify", args, paths.verify_dir(a, agent, s.skill, seed, root)))
    return jobs


def last_error(log_file: Path) -> str:
    """The line of a failed job's log that says what went wrong.

    Its last ``error:`` line, else its last line that is not Hydra's hint.
    """
    lines = [ln for ln in log_file.read_text().splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("error:")]
    plain = [ln for ln in lines if "HYDRA_FULL_ERROR" not in ln]
    return (errors or plain or ["(no output)"])[-1]


def run_waves(waves: Sequence[Sequence[Job]], parallel: int, logs: Path) -> None:
    """Run every job not done yet, wave by wave, ``parallel`` at a time; print progress.

    Raises:
        RuntimeError: naming the first job that failed and its log (the jobs running
            beside it finish first; later waves do not start).

    """
    logs.mkdir(parents=True, exist_ok=True)
    for wave in waves:
        todo = [job for job in wave if not job.done()]
        skipped = len(wave) - len(todo)
        if skipped:
            log.info(
                "%d of %d %s jobs done already", skipped, len(wave), wave[0].stage if wave else ""
            )
        running: list[tuple[Job, subprocess.Popen, Path, float]] = []
        failed: list[tuple[Job, Path]] = []
        queue = list(todo)
        while queue or running:
            while queue and len(running) < parallel and not failed:
                job = queue.pop(0)
                if job.done():  # finished since the wave began (by another run of the command)
                    continue
                name = "-".join(job.out_dir.parts[-3:])
                path = logs / f"{name}.log"
                with path.open("w") as out:
                    proc = subprocess.Popen(job.command(), stdout=out, stderr=subprocess.STDOUT)
                running.append((job, proc, path, time.monotonic()))
                log.info("started %s -> %s", job.stage, job.out_dir)
            time.sleep(0.5)
            for item in list(running):
                job, proc, path, started = item
                if proc.poll() is None:
                    continue
                running.remove(item)
                if proc.returncode != 0:
                    failed.append((job, path))
                else:
                    log.info(
                        "done %s -> %s (%.0f s)", job.stage, job.out_dir, time.monotonic() - started
                    )
            if failed and not running:
                job, path = failed[0]
                raise RuntimeError(
                    f"{job.stage} -> {job.out_dir} failed ({path}): {last_error(path)}"
                )
