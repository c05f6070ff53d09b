"""The study's wall time per stage, and how busy the cores were: ``bench study``.

``python -m pipeline.bench study [--dir D] [-- DVC REPRO ARGS]``

Runs ``dvc repro`` in a checkout of the project (by default the current directory) while a
thread samples the machine's CPU counters (``/proc/stat``) every ``interval`` seconds; then
reads the study's MLflow runs of that repro (experiment ``name`` of ``conf/study.yaml``,
started after the repro) and prints one row per stage and agent: its runs, the wall time
they covered (the union of their intervals: runs of one stage that ran at once count
once), the sum of their durations, and the mean number of busy cores meanwhile; the
last row is the time outside every run (process start-up, imports, DVC's own work).
The cores are the whole machine's: measure on a quiet one.
"""

import shutil
import subprocess
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import yaml


def cpu_jiffies() -> tuple[int, int]:
    """(busy, total) CPU time of all cores since boot, in jiffies (``/proc/stat``)."""
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    idle = fields[3] + fields[4]  # idle + iowait
    return sum(fields) - idle, sum(fields)


@dataclass(frozen=True)
class Sample:
    """Busy cores over the interval that ends at ``t`` (wall clock, seconds)."""

    t: float
    busy_cores: float


class CpuSampler:
    """Samples the machine's busy cores every ``interval`` seconds in a thread."""

    def __init__(self, interval: float = 1.0) -> None:
        self.interval, self.samples = interval, []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self.cores = len([ln for ln in Path("/proc/stat").read_text().splitlines()
                          if ln.startswith("cpu") and ln[3:4].isdigit()])  # fmt: skip

    def _run(self) -> None:
        busy, total = cpu_jiffies()
        while not self._stop.wait(self.interval):
            b, t = cpu_jiffies()
            if t > total:
                self.samples.append(Sample(time.time(), self.cores * (b - busy) / (t - total)))
            busy, total = b, t

    def __enter__(self) -> "CpuSampler":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


def union(intervals: Iterable[tuple[float, float]]) -> list[tuple[float, float]]:
    """The union of closed intervals as disjoint sorted intervals."""
    merged: list[tuple[float, float]] = []
    for a, b in sorted(intervals):
        if merged and a <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    return merged


def gaps(
    intervals: list[tuple[float, float]], start: float, end: float
) -> list[tuple[float, float]]:
    """The parts of ``[start, end]`` outside the disjoint sorted ``intervals``."""
    bounds = [start, *[x for ab in intervals for x in ab], end]
    pairs = zip(bounds[::2], bounds[1::2], strict=True)
    return [(a, b) for a, b in pairs if b > a]


def length(intervals: list[tuple[float, float]]) -> float:
    """Total length of disjoint intervals."""
    return sum(b - a for a, b in intervals)


def mean_busy(samples: list[Sample], intervals: list[tuple[float, float]]) -> float:
    """Mean busy cores over the samples that end inside ``intervals`` (NaN: none)."""
    inside = [s.busy_cores for s in samples if any(a < s.t <= b for a, b in intervals)]
    return sum(inside) / len(inside) if inside else float("nan")


def stage_runs(store: str, experiment: str, since_ms: int) -> list[dict]:
    """The finished stage runs of ``experiment`` started after ``since_ms``: stage, agent, times."""
    from mlflow.tracking import MlflowClient

    client = MlflowClient(tracking_uri=store)
    exp = client.get_experiment_by_name(experiment)
    if exp is None:
        raise ValueError(f"no MLflow experiment {experiment!r} in {store}")
    runs = client.search_runs(
        [exp.experiment_id], f"attributes.start_time > {since_ms}", max_results=5000
    )
    return [
        {
            "stage": r.data.tags["stage"],
            "agent": r.data.tags.get("agent", ""),
            "start": r.info.start_time / 1000,
            "end": r.info.end_time / 1000,
        }
        for r in runs
        if "stage" in r.data.tags and r.info.end_time
    ]


def table(runs: list[dict], samples: list[Sample], start: float, end: float) -> str:
    """The per-stage Markdown table of a repro from ``start`` to ``end``."""
    lines = [
        "| stage | agent | runs | wall s | sum of runs s | busy cores |",
        "|---|---|---|---|---|---|",
    ]
    order = ["train", "extract", "retrain", "verify", "transfer", "report"]
    groups = sorted({(r["stage"], r["agent"]) for r in runs},
                    key=lambda g: (order.index(g[0]) if g[0] in order else 99, g[1]))  # fmt: skip
    for stage, agent in groups:
        mine = [r for r in runs if (r["stage"], r["agent"]) == (stage, agent)]
        spans = union((r["start"], r["end"]) for r in mine)
        total = sum(r["end"] - r["start"] for r in mine)
        lines.append(
            f"| {stage} | {agent or '-'} | {len(mine)} | {length(spans):.0f} | {total:.0f} | "
            f"{mean_busy(samples, spans):.2f} |"
        )
    inside = union((r["start"], r["end"]) for r in runs)
    outside = gaps(inside, start, end)
    busy = mean_busy(samples, outside)
    lines.append(f"| outside runs | - | - | {length(outside):.0f} | - | {busy:.2f} |")
    lines.append(
        f"| **whole repro** | | {len(runs)} | {end - start:.0f} | | "
        f"{mean_busy(samples, [(start, end)]):.2f} |"
    )
    return "\n".join(lines)


def main(directory: str, dvc_args: list[str], interval: float) -> None:
    """Run ``dvc repro`` in ``directory``, then print the per-stage table."""
    root = Path(directory).resolve()
    if not (root / "dvc.yaml").is_file() or not (root / "conf" / "study.yaml").is_file():
        raise SystemExit(f"error: {root} has no dvc.yaml or conf/study.yaml: give --dir a checkout")
    if shutil.which("dvc") is None:
        raise SystemExit(
            "error: dvc is not on PATH: activate the project's environment "
            "(e.g. source .venv/bin/activate), whose python the stages run too"
        )
    study = yaml.safe_load((root / "conf" / "study.yaml").read_text())
    start = time.time()
    with CpuSampler(interval) as sampler:
        done = subprocess.run(["dvc", "repro", *dvc_args], cwd=root)
    end = time.time()
    if done.returncode:
        raise SystemExit(f"error: dvc repro failed (exit {done.returncode})")
    runs = stage_runs(f"sqlite:///{root / 'mlflow.db'}", study["name"], int(start * 1000))
    print(f"\ndvc repro in {root}: {end - start:.0f} s wall, {len(runs)} stage runs, "
          f"{sampler.cores} cores\n")  # fmt: skip
    print(table(runs, sampler.samples, start, end))
