"""The MLflow UI as a user opens it: a real server and headless Chromium (Debian's package).

Measured facts this checks (MLflow 3.18): the experiment page without a workflow type
lands on the GenAI "Send your first trace" page, the documented URL
(``#/experiments/<id>?workflowType=machine_learning``) on the runs table, whose run names
begin with their stage, a run's page shows its headline (the description the stages set)
and its artefacts tab lists ``trajectories.png``. With ``URF_SCREENSHOTS=docs/figures``
the test also saves the screenshots that docs/tracking.md shows.
"""

import json
import os
import shutil
import time
from pathlib import Path

import pytest
from support import Chromium, compose_config, mlflow_servers

from pipeline.stages.train import run as train

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        CHROMIUM is None and not os.environ.get("CI"),
        reason="no chromium here (CI installs Debian's package: .ci/run)",
    ),
]


def page(url: str, ready: str, profile: Path, shot: str | None = None) -> str:
    """The DOM of ``url`` in a fresh headless Chromium, once ``ready`` is in it and it settled.

    (The page never showing ``ready`` fails the test; settled: the DOM the same twice, half a
    second apart, or 10 s gone by.) With ``URF_SCREENSHOTS`` set, it also saves the
    screenshot ``shot``.png.
    """
    assert CHROMIUM, "chromium is not installed (.ci/run installs it)"
    browser = Chromium(CHROMIUM, profile)
    try:
        browser.goto(url)
        browser.wait_for(f"document.documentElement?.outerHTML.includes({json.dumps(ready)})")
        dom, deadline = None, time.monotonic() + 10
        while (now := browser.dom()) != dom and time.monotonic() < deadline:
            dom = now
            time.sleep(0.5)
        if shot and (folder := os.environ.get("URF_SCREENSHOTS")):
            browser.screenshot(Path(folder).resolve() / f"{shot}.png")
        return now
    finally:
        browser.close()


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
        profiles = (tmp_path / f"profile{i}" for i in range(4))
        first_trace = "Send your first trace"
        landing = page(base, first_trace, next(profiles))  # MLflow 3's default: why the docs' URL
        runs = page(f"{base}{ml}", run.info.run_name, next(profiles), "mlflow_runs_table")
        one = page(
            f"{base}/runs/{run.info.run_id}{ml}", headline, next(profiles), "mlflow_run_page"
        )
        files = page(
            f"{base}/runs/{run.info.run_id}/artifacts{ml}", "trajectories.png", next(profiles)
        )
    assert first_trace in landing
    assert run.info.run_name.startswith("train-") and run.info.run_name in runs
    assert first_trace not in runs
    assert headline.startswith("success ") and headline in one
    assert "trajectories.png" in files and "learning_curve.png" in files
