"""Finding the runs of a study again: which MLflow run wrote an output directory."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pipeline.tracking.settings import Settings, _sqlite_path


def store_uri(s: Settings) -> str:
    """The URI MLflow's client is given (a relative SQLite path made absolute)."""
    return f"sqlite:///{_sqlite_path(s.uri)}" if s.uri.startswith("sqlite:///") else s.uri


def stage_runs(tracking: Mapping[str, Any], stage: str) -> dict[str, tuple[str, str]]:
    """``{absolute out_dir: (experiment id, run id)}``: the latest FINISHED run of ``stage``.

    Empty when tracking is off, or the store or the experiment does not exist yet.
    """
    s = Settings.from_mapping(tracking)
    if not s.enabled or (s.uri.startswith("sqlite:///") and not _sqlite_path(s.uri).is_file()):
        return {}  # nothing tracked yet (and no empty database made)
    from mlflow.tracking import MlflowClient

    client = MlflowClient(tracking_uri=store_uri(s))
    exp = client.get_experiment_by_name(s.experiment)
    if exp is None:
        return {}
    runs = client.search_runs(
        [exp.experiment_id],
        filter_string=f"tags.stage = '{stage}' and attributes.status = 'FINISHED'",
        order_by=["attributes.start_time DESC"],
        max_results=10000,
    )
    found: dict[str, tuple[str, str]] = {}
    for run in runs:
        out_dir = run.data.tags.get("out_dir")
        if out_dir:
            found.setdefault(out_dir, (exp.experiment_id, run.info.run_id))
    return found


def run_link(tracking: Mapping[str, Any], experiment_id: str, run_id: str) -> str:
    """A Markdown cell for a run: a link into the MLflow UI for a server, else its id."""
    uri = Settings.from_mapping(tracking).uri.rstrip("/")
    if uri.startswith(("http://", "https://")):
        return f"[{run_id[:8]}]({uri}/#/experiments/{experiment_id}/runs/{run_id})"
    return f"`{run_id[:8]}`"
