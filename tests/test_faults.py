"""Fault injection: train runs killed at random moments by SIGKILL and SIGTERM.

Real stage processes, a real MLflow SQLite store. After every kill, ``out_dir`` is the
complete previous result or the complete new one, no temporary file is in it or in MLflow's
artefacts, and no MLflow run is left RUNNING: a SIGTERM ends it KILLED, and so does the
tracker process of a job killed by SIGKILL (it logs the run, and sees the job's pipe close).
A killed DQN resumes and finishes its budget.
"""

import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from mlflow.tracking import MlflowClient
from support import TINY_DQN, TRAIN_OUTPUTS

from pipeline.core.io import load_npz
from pipeline.core.staging import STAGE_RECORD, checkpoint_dir

pytestmark = [pytest.mark.slow, pytest.mark.faults]

REPO = Path(__file__).resolve().parents[1]
EXPERIMENT = "faults"
TAGGED = re.compile(r"\.(tmp|old)-\w+-\d+")  # pipeline.core.io's temporary names
TABULAR = [
    "arena=open",
    "agent.total_steps=4000",
    "arena.copies=8",
    "eval.episodes=8",
    "eval.trajectories=2",
    "agent.select_every_steps=2000",
    "agent.select_episodes=4",
]
DQN = [
    *TINY_DQN,
    "arena=open",
    "agent.total_steps=4096",
    "agent.checkpoint.every_steps=512",
    "arena.copies=8",
    "agent.select_episodes=0",
    "eval.episodes=8",
    "eval.trajectories=2",
]


@pytest.fixture(scope="module")
def template_db(tmp_path_factory):
    """An empty MLflow database with its tables (creating them takes seconds): copy it."""
    path = tmp_path_factory.mktemp("template") / "mlflow.db"
    MlflowClient(tracking_uri=f"sqlite:///{path}")
    return path


class Runs:
    """Train runs into one ``out_dir`` (``<tmp>/runs/run``), logged to ``<tmp>/mlflow.db``."""

    def __init__(self, tmp_path: Path, template_db: Path, args: list[str]) -> None:
        shutil.copy(template_db, tmp_path / "mlflow.db")
        self.tmp, self.out = tmp_path, tmp_path / "runs" / "run"
        self.uri = f"sqlite:///{tmp_path}/mlflow.db"
        self.args = [
            *args,
            f"out_dir={self.out}",
            f"tracking.uri={self.uri}",
            f"tracking.experiment={EXPERIMENT}",
        ]

    def start(self, *more: str) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-m", "pipeline.stages.train", *self.args, *more],
            cwd=self.tmp,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "PYTHONPATH": str(REPO)},
        )

    def complete(self, *more: str) -> float:
        """Run to the end; its wall time."""
        t0 = time.monotonic()
        proc = self.start(*more)
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err[-3000:]
        return time.monotonic() - t0

    def mlflow_runs(self) -> list:
        client = MlflowClient(tracking_uri=self.uri)
        exp = client.get_experiment_by_name(EXPERIMENT)
        return client.search_runs([exp.experiment_id]) if exp else []

    def status_of(self, pid: int) -> str | None:
        """The MLflow status of process ``pid``'s run (None: it never started one)."""
        found = [r.info.status for r in self.mlflow_runs() if r.data.tags.get("pid") == str(pid)]
        assert len(found) <= 1
        return found[0] if found else None


def kill(proc: subprocess.Popen, sig: signal.Signals, delay: float) -> int:
    """Send ``sig`` after ``delay`` seconds (unless it ended before); its return code."""
    try:
        proc.wait(timeout=delay)
    except subprocess.TimeoutExpired:
        proc.send_signal(sig)
    proc.communicate(timeout=120)
    return proc.returncode


def files(directory: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(directory)): p.read_bytes() for p in directory.rglob("*") if p.is_file()
    }


def model_seed(out: Path, model: str) -> int:
    if model == "q_table.npz":
        return load_npz(out / model)[0]["seed"]
    return torch.load(out / model, weights_only=True)["meta"]["seed"]


def check_complete(out: Path, model: str, seed: int, steps: int) -> None:
    """``out`` holds every artefact of the finished run with ``seed``."""
    for name in (STAGE_RECORD, model, *TRAIN_OUTPUTS, "trajectories.png", ".hydra/config.yaml"):
        assert (out / name).stat().st_size > 0, name
    assert json.loads((out / "metrics.json").read_text())["train/steps"] == steps
    assert f"seed={seed}" in (out / ".hydra" / "overrides.yaml").read_text()
    assert model_seed(out, model) == seed


def check_no_temporary_files(runs: Runs) -> None:
    """Nothing with a temporary name in ``out_dir`` or among MLflow's artefacts."""
    if runs.out.exists():
        assert not [p for p in runs.out.rglob("*") if TAGGED.search(p.name)]
        assert not list(runs.out.rglob("checkpoint.pt"))
    uploaded = list((runs.tmp / "mlruns").rglob("*"))
    assert not [p for p in uploaded if TAGGED.search(p.name) or "checkpoint" in p.name]


def check_previous_or_new(runs: Runs, before: dict | None, model: str, seed: int, steps: int):
    """``out_dir`` is what it was, or the complete result of the run with ``seed``; it now."""
    now = files(runs.out) if runs.out.exists() else None
    if now != before:
        check_complete(runs.out, model, seed, steps)
    check_no_temporary_files(runs)
    return now


def test_tabular_runs_killed_at_random_moments(tmp_path, template_db):
    runs = Runs(tmp_path, template_db, TABULAR)
    wall = runs.complete("seed=0")
    before = files(runs.out)
    rng = random.Random()
    signals = [signal.SIGKILL, signal.SIGTERM] * 2
    rng.shuffle(signals)
    trials = []
    for seed, sig in enumerate(signals, start=1):
        delay = rng.uniform(0.2, 1.2 * wall)  # start-up, training, writing, swap, upload
        proc = runs.start(f"seed={seed}")
        code = kill(proc, sig, delay)
        trials.append((sig.name, round(delay, 2), code))
        print("trial (signal, delay s, exit status):", trials[-1], flush=True)  # on failure
        before = check_previous_or_new(runs, before, "q_table.npz", seed, 4000)
        if sig == signal.SIGTERM and code != -signal.SIGTERM:  # -15: before the handler
            assert code in (0, 128 + signal.SIGTERM), trials
            assert runs.status_of(proc.pid) in (None, "KILLED", "FINISHED"), trials
    runs.complete("seed=99")
    check_complete(runs.out, "q_table.npz", 99, 4000)
    check_no_temporary_files(runs)
    assert [p.name for p in runs.out.parent.iterdir()] == ["run"], trials  # stale ones removed
    left = [r.data.tags["pid"] for r in runs.mlflow_runs() if r.info.status == "RUNNING"]
    assert not left, trials  # SIGKILLed jobs' runs were ended by their trackers


def test_a_killed_dqn_resumes_and_finishes_its_budget(tmp_path, template_db):
    runs = Runs(tmp_path, template_db, DQN)
    saved = checkpoint_dir(runs.out) / "checkpoint.pt"
    before = None  # no out_dir yet: the previous result is nothing
    signals = [signal.SIGKILL, signal.SIGTERM]
    random.shuffle(signals)
    for seed, sig in enumerate(signals, start=1):  # into nothing, then over a finished run
        proc = runs.start(f"seed={seed}")
        deadline = time.monotonic() + 120
        while not saved.is_file():
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
            time.sleep(0.1)
        delay = random.uniform(0.0, 1.5)  # after the first checkpoint
        code = kill(proc, sig, delay)
        print("trial (signal, delay s, exit status):", (sig.name, delay, code), flush=True)
        before = check_previous_or_new(runs, before, "q_net.pt", seed, 4096)
        if not saved.is_file():  # it finished (and swapped in) before the signal
            continue
        assert code == (-signal.SIGKILL if sig == signal.SIGKILL else 128 + signal.SIGTERM)
        # SIGKILL too: the job's tracker process ended the run (its stderr is the job's, so
        # communicate() returned once the tracker had ended)
        assert runs.status_of(proc.pid) == "KILLED"
        runs.complete(f"seed={seed}", "resume=true")
        check_complete(runs.out, "q_net.pt", seed, 4096)  # the whole budget
        check_no_temporary_files(runs)
        assert [p.name for p in runs.out.parent.iterdir()] == ["run"]
        before = files(runs.out)
    if any(r.info.status == "RUNNING" for r in runs.mlflow_runs()):  # SIGKILL after the swap
        runs.complete("seed=3")  # ... is ended by the next run into out_dir
    assert not [r for r in runs.mlflow_runs() if r.info.status == "RUNNING"]
