"""A tracked stage's start-up, against another checkout: ``bench startup``.

``python -m pipeline.bench startup --baseline DIR [--repeats N]``

Times a tiny train (:data:`TINY`, 64 steps: almost all of it is start-up, imports and the
MLflow run) as whole processes, ``tracking=local`` on one existing SQLite store in a
temporary directory, alternating this checkout and the ``--baseline`` checkout (each run
with its own directory as cwd and ``PYTHONPATH``, so its own code is imported) ``N`` times;
then this checkout ``N`` times with ``tracking=off`` for reference. One untimed run of each
checkout first makes the store and the experiment. Prints each run's wall time, the
medians and the ratio baseline / this. The machine's other load counts too: compare
alternated runs of one call, not figures from different calls.
"""

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: The tiny train: 64 steps of the smoke experiment.
TINY = ["experiment=smoke", "agent.total_steps=64"]
HERE = Path(__file__).resolve().parents[2]


def tiny_train(checkout: Path, work: Path, tracking: list[str]) -> float:
    """Wall seconds of one tiny train with ``checkout``'s code (raises if it fails).

    Also prints the CPU seconds of its processes (the tracker's included): with no idle
    core, overlapping MLflow's start-up with the stage gains nothing.
    """
    cmd = [sys.executable, "-m", "pipeline.stages.train", *TINY, *tracking]
    cmd.append(f"out_dir={work / 'out' / checkout.name}")
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    t0, cpu0 = time.perf_counter(), _children_cpu()
    done = subprocess.run(cmd, cwd=checkout, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    print(
        f"    {checkout.name}: {' '.join(tracking[:1])} wall {wall:6.2f} s, cpu "
        f"{_children_cpu() - cpu0:5.2f} s, load {os.getloadavg()[0]:.1f}",
        flush=True,
    )
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} in {checkout} failed:\n{done.stderr[-2000:]}")
    return wall


def _children_cpu() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def main(baseline: str, repeats: int) -> None:
    """Run the comparison and print it."""
    base = Path(baseline).resolve()
    if not (base / "pipeline" / "stages" / "train.py").is_file():
        raise SystemExit(f"error: --baseline {baseline}: not a checkout of the project")
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        work = Path(tmp)
        local = ["tracking=local", f"tracking.uri=sqlite:///{work / 'mlflow.db'}"]
        times: dict[str, list[float]] = {"this": [], "baseline": [], "this, tracking=off": []}
        for checkout in (HERE, base):  # the store and the experiment exist from here on
            tiny_train(checkout, work, local)
        for _ in range(repeats):
            for name, checkout in (("this", HERE), ("baseline", base)):
                times[name].append(tiny_train(checkout, work, local))
        for _ in range(repeats):
            times["this, tracking=off"].append(tiny_train(HERE, work, ["tracking=off"]))
    print(f"\ntiny train ({' '.join(TINY)}), median of {repeats}:")
    medians = {name: statistics.median(ts) for name, ts in times.items()}
    for name, ts in times.items():
        runs = " ".join(f"{t:.2f}" for t in ts)
        print(f"  {name:<19} {medians[name]:6.2f} s   ({runs})")
    print(f"  this: {HERE}   baseline: {base}")
    print(f"  ratio baseline / this (tracking=local): {medians['baseline'] / medians['this']:.2f}")
