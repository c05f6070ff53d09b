"""The sweep-parent protocol (see the package docstring) and the experiment lookup."""

from __future__ import annotations

import re
from typing import Any

from pipeline.tracking.settings import _sqlite_path, deleted_experiment


def _experiment_id(client: Any, name: str, uri: str) -> str:
    """The id of experiment ``name``, created if missing (race-tolerant).

    A new experiment in a SQLite store keeps its artefacts beside the database, in
    ``mlruns/<experiment>/<run id>/artifacts`` (a server decides for itself).
    """
    from mlflow.exceptions import MlflowException

    exp = client.get_experiment_by_name(name)
    if exp is None:
        location = None
        if uri.startswith("sqlite:///"):
            folder = re.sub(r"[^\w.-]+", "_", name)
            location = (_sqlite_path(uri).parent / "mlruns" / folder).as_uri()
        try:
            return client.create_experiment(name, artifact_location=location)
        except MlflowException:  # created meanwhile by another job
            exp = client.get_experiment_by_name(name)
            if exp is None:
                raise
    if exp.lifecycle_stage != "active":
        raise ValueError(deleted_experiment(name, uri, exp.experiment_id))
    return exp.experiment_id


def _canonical_parent(client: Any, exp_id: str, sweep_id: str) -> str | None:
    """The oldest active parent run of ``sweep_id`` (ties: smallest run id), if any."""
    runs = client.search_runs(
        [exp_id],
        filter_string=f"tags.sweep_id = '{sweep_id}' and tags.is_parent = 'true'",
        max_results=1000,
    )
    if not runs:
        return None
    return min(runs, key=lambda r: (r.info.start_time, r.info.run_id)).info.run_id


def _parent_run(client: Any, exp_id: str, sweep_id: str, tags: dict[str, str]) -> tuple[str, str]:
    """``(canonical parent id, id of a parent this job created or "")``, found or created."""
    found = _canonical_parent(client, exp_id, sweep_id)
    if found:
        return found, ""
    name = f"sweep {sweep_id}"
    mine = client.create_run(
        exp_id, tags={**tags, "sweep_id": sweep_id, "is_parent": "true"}, run_name=name
    ).info.run_id
    canonical = _canonical_parent(client, exp_id, sweep_id) or mine
    if canonical != mine:  # lost a race: another job's parent is older
        client.delete_run(mine)
        mine = ""
    return canonical, mine


def _settle_parent(
    client: Any, exp_id: str, sweep_id: str, run_id: str, parent: str, mine: str
) -> None:
    """At a job's end: point at the canonical parent, delete a losing own one, end it now."""
    canonical = _canonical_parent(client, exp_id, sweep_id) or parent
    if canonical != parent:
        client.set_tag(run_id, "mlflow.parentRunId", canonical)
    if mine and mine != canonical:
        client.delete_run(mine)
    client.set_terminated(canonical, "FINISHED")
