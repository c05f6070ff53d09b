"""Hydra multirun sweeps, one by one and as Ray tasks, with MLflow runs grouped per sweep."""

import csv
import subprocess
import sys

import pytest
from mlflow.tracking import MlflowClient

from pipeline.core.io import load_npz

pytestmark = pytest.mark.slow

TINY = [
    "agent.total_steps=2000",
    "arena.copies=4",
    "eval.episodes=4",
    "eval.trajectories=2",
    "agent.select_episodes=0",
]


def multirun(tmp_path, *args):
    return subprocess.run(
        [sys.executable, "-m", "pipeline.stages.train", "--multirun", *args, *TINY],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )


def sweep(tmp_path, *args):
    return multirun(
        tmp_path,
        *args,
        f"hydra.sweep.dir={tmp_path}/sweep",
        f"tracking.uri=sqlite:///{tmp_path}/mlflow.db",
        "out_dir=" + str(tmp_path) + "/runs/${arena.name}-${seed}",
    )


def test_every_job_of_a_sweep_writes_its_own_out_dir(tmp_path):
    # the jobs differ in an override that no default path names
    proc = multirun(
        tmp_path, "agent.gamma=0.5,0.99", f"hydra.sweep.dir={tmp_path}/sweep", "tracking=off"
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    with (tmp_path / "sweep" / "summary.csv").open() as f:
        rows = list(csv.DictReader(f))
    listed = [row["out_dir"] for row in rows]
    name = "train/obstacles/qlearning-seed0"
    assert listed == [f"{tmp_path}/sweep/0/{name}", f"{tmp_path}/sweep/1/{name}"]
    gammas = [load_npz(f"{out}/q_table.npz")[0]["agent"]["gamma"] for out in listed]
    assert gammas == [0.5, 0.99]  # both results intact, each job's own
    assert not (tmp_path / "runs").exists()  # a plain run's default is not a sweep's


@pytest.mark.parametrize("launcher", ["basic", "ray"])
def test_sweep_runs_every_job_and_summarises(tmp_path, launcher):
    extra = (
        ["hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2"] if launcher == "ray" else []
    )
    proc = sweep(tmp_path, *extra, "arena=open,corridor", "seed=0")
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = (tmp_path / "sweep" / "summary.md").read_text()
    assert (
        "| 0 | open | qlearning | 0 |" in summary and "| 1 | corridor | qlearning | 0 |" in summary
    )
    assert "sweep summary (2 jobs" in proc.stdout
    assert (tmp_path / "sweep" / "summary.csv").is_file()
    for name in ("open-0", "corridor-0"):
        assert (tmp_path / "runs" / name / "metrics.json").is_file()

    client = MlflowClient(f"sqlite:///{tmp_path}/mlflow.db")
    runs = client.search_runs([client.get_experiment_by_name("urf-study").experiment_id])
    children = [r for r in runs if r.data.tags.get("is_parent") != "true"]
    assert sorted(r.data.tags["arena"] for r in children) == ["corridor", "open"]
    assert {r.info.status for r in children} == {"FINISHED"}
    assert len({r.data.tags["mlflow.parentRunId"] for r in children}) == 1
    assert all(r.data.params["arena.name"] == r.data.tags["arena"] for r in children)


def test_a_failing_job_does_not_stop_the_sweep_and_the_summary_lists_it(tmp_path):
    proc = sweep(tmp_path, "agent.gamma=0.9,1.5,0.95", "tracking=off")
    assert proc.returncode == 1
    assert "error: agent.gamma must be in [0, 1), got 1.5\n" in proc.stderr  # Hydra's last word
    assert "Traceback" not in proc.stderr
    summary = (tmp_path / "sweep" / "summary.md").read_text().splitlines()
    assert len(summary) == 2 + 3  # header, rule, one row per job
    assert "| 1 | obstacles | qlearning | 0 | FAILED: agent.gamma must be in [0, 1)" in summary[3]
    for job, line in ((0, summary[2]), (2, summary[4])):
        assert line.startswith(f"| {job} | obstacles |") and "FAILED" not in line
    with (tmp_path / "sweep" / "summary.csv").open() as f:
        assert [r["status"] for r in csv.DictReader(f)] == ["ok", "failed", "ok"]
