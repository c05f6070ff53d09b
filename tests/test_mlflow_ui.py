"""The MLflow UI as a user opens it: a real server and headless Chromium (Debian's package).

Measured facts this checks (MLflow 3.18): the experiment page without a workflow type
lands on the GenAI "Send your first trace" page, the documented URL
(``#/experiments/<id>?workflowType=machine_learning``) on the runs table, whose run names
begin with their stage, a run's page shows its headline (the description the stages set)
and its artefacts tab lists ``trajectories.png``. With ``URF_SCREENSHOTS=docs/figures``
the test also saves the screenshots that docs/tracking.md shows.
"""

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from support import compose_config, mlflow_servers

from pipeline.stages.train import run as train

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        CHROMIUM is None and not os.environ.get("CI"),
        reason="no chromium here (CI installs Debian's package: .ci/run)",
    ),
]


def browse(url: str, *action: str) -> str:
    """Chromium's output for ``url`` after its scripts ran (a fresh profile each time)."""
    assert CHROMIUM, "chromium is not installed (.ci/run installs it)"
    proc = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--window-size=1400,900",
         "--virtual-time-budget=20000", *action, url],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    return proc.stdout


def page(url: str, shot: str | None = None) -> str:
    """The DOM of ``url``; with ``URF_SCREENSHOTS`` set, also its screenshot ``shot``.png."""
    folder = os.environ.get("URF_SCREENSHOTS")
    if shot and folder:
        browse(url, f"--screenshot={Path(folder).resolve() / f'{shot}.png'}")
    return browse(url, "--dump-dom")


def test_the_documented_url_opens_the_runs_table_and_a_run_shows_its_headline(tmp_path):
    from mlflow.tracking import MlflowClient

    db = tmp_path / "server0.db"
    cfg = compose_config(
        f"out_dir={tmp_path / 'run'}",
        f"tracking.uri=sqlite:///{db}",
        "tracking.experiment=ui",
        "agent.total_steps=640",
        "arena.copies=8",
        "agent.select_episodes=0",
        "eval.episodes=8",
        "eval.trajectories=2",
    )
    train(cfg)
    (run,) = MlflowClient(f"sqlite:///{db}").search_runs(
        [MlflowClient(f"sqlite:///{db}").get_experiment_by_name("ui").experiment_id]
    )
    exp_id, headline = run.info.experiment_id, run.data.tags["mlflow.note.content"]
    with mlflow_servers(tmp_path, ()) as (port,):
        base = f"http://127.0.0.1:{port}/#/experiments/{exp_id}"
        ml = "?workflowType=machine_learning"
        landing = page(base)
        runs = page(f"{base}{ml}", "mlflow_runs_table")
        one = page(f"{base}/runs/{run.info.run_id}{ml}", "mlflow_run_page")
        files = page(f"{base}/runs/{run.info.run_id}/artifacts{ml}")
    assert "Send your first trace" in landing  # MLflow 3's default: why the docs' URL
    assert run.info.run_name.startswith("train-") and run.info.run_name in runs
    assert "Send your first trace" not in runs
    assert headline.startswith("success ") and headline in one
    assert "trajectories.png" in files and "learning_curve.png" in files
