"""What the tracker process does with MLflow: one run, from its start to its end.

Only the tracker process (:mod:`pipeline.tracking.tracker`) imports this module's MLflow
calls; a stage's own process never does.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
from collections.abc import Iterable, Mapping
from typing import Any

from pipeline.core.writers import process_ended
from pipeline.tracking.lookup import stage_runs
from pipeline.tracking.params import MAX_TAG_VAL_LENGTH, _cut, flatten_config
from pipeline.tracking.store import _init_lock
from pipeline.tracking.sweeps import _experiment_id, _parent_run, _settle_parent

log = logging.getLogger(__package__)

#: The resolved config, as an artefact of every run.
CONFIG_ARTIFACT = "resolved_config.yaml"
#: The ``error`` tag of a run that :func:`end_stale_runs` ended.
STALE = (
    "its process ended without ending the run (killed by SIGKILL?); ended by a later run "
    "into the same out_dir"
)


def end_stale_runs(client: Any, exp_id: str, out_dir: str) -> list[str]:
    """End as KILLED the RUNNING runs into ``out_dir`` whose process (on this host) has ended.

    Nothing can end the MLflow run of a process killed by SIGKILL; the next run into the
    same ``out_dir`` does, if that process ran on this host (its ``host`` and ``pid`` tags).
    Runs of other hosts and of processes still alive are left alone.

    Returns:
        The ids of the runs ended.

    """
    if "'" in out_dir:  # not expressible in a filter string
        return []
    found = client.search_runs(
        [exp_id],
        filter_string=f"tags.out_dir = '{out_dir}' and attributes.status = 'RUNNING'",
        max_results=100,
    )
    ended = []
    for run in found:
        host, pid = run.data.tags.get("host"), run.data.tags.get("pid", "")
        if host and pid.isdigit() and process_ended(host, int(pid)):
            client.set_tag(run.info.run_id, "error", STALE)
            client.set_terminated(run.info.run_id, "KILLED")
            log.warning("tracking: ended stale MLflow run %s (KILLED)", run.info.run_id)
            ended.append(run.info.run_id)
    return ended


class Session:
    """One MLflow run: started by the constructor, logged to by the methods, ended by :meth:`end`.

    Args:
        uri: the store (:func:`~pipeline.tracking.lookup.store_uri`).
        tracking: the ``tracking`` config group, as a plain dict.
        config: the job's resolved config (plain); its params and :data:`CONFIG_ARTIFACT`.
        tags: every tag of the run (``sweep_id`` in a sweep).
        run_name: the run's name, or None.

    """

    def __init__(
        self,
        uri: str,
        tracking: Mapping[str, Any],
        config: Mapping[str, Any],
        tags: Mapping[str, str],
        run_name: str | None,
    ) -> None:
        from mlflow.entities import Param
        from mlflow.tracking import MlflowClient

        self.uri, self._tracking = uri, dict(tracking)
        tags = dict(tags)
        self._sweep_id = tags.get("sweep_id")
        with _init_lock(uri):  # the client creates the store (and a new database's tables)
            self._client = client = MlflowClient(tracking_uri=uri)
            self._exp_id = _experiment_id(client, str(tracking["experiment"]), uri)
            if "out_dir" in tags:
                end_stale_runs(client, self._exp_id, tags["out_dir"])
            self._parent = self._mine = ""
            if self._sweep_id:
                shared = {k: tags[k] for k in ("git_commit", "mlflow.user") if k in tags}
                self._parent, self._mine = _parent_run(client, self._exp_id, self._sweep_id, shared)
                tags["mlflow.parentRunId"] = self._parent
        self.run_id = client.create_run(self._exp_id, tags=tags, run_name=run_name).info.run_id
        params = flatten_config(config)
        client.log_batch(self.run_id, params=[Param(k, v) for k, v in params.items()])
        client.log_dict(self.run_id, dict(config), CONFIG_ARTIFACT)

    def log_metrics(self, points: Iterable[tuple[str, float, int, int]]) -> None:
        """``(key, value, timestamp ms, step)`` points, in batches of 1000 (MLflow's own)."""
        from mlflow.entities import Metric

        metrics = [Metric(key, x, ms, step) for key, x, ms, step in points]
        self._client.log_batch(self.run_id, metrics=metrics)

    def set_tags(self, tags: Mapping[str, str]) -> None:
        """Add tags to the run."""
        from mlflow.entities import RunTag

        self._client.log_batch(self.run_id, tags=[RunTag(k, v) for k, v in tags.items()])

    def tag_upstream(self, inputs: Iterable[tuple[str, str, str]]) -> None:
        """Tag ``upstream.<key>`` with the latest FINISHED run of ``stage`` into each ``path``.

        ``inputs`` holds ``(key, stage, absolute path)``; paths no finished run wrote get no
        tag.
        """
        inputs = list(inputs)
        runs = {stage: stage_runs(self._tracking, stage) for stage in {s for _, s, _ in inputs}}
        found = {
            f"upstream.{key}": hit[1]
            for key, stage, path in inputs
            if (hit := runs[stage].get(path))
        }
        if found:
            self.set_tags(found)

    def preload(self, modules: Iterable[str]) -> None:
        """Import ``modules`` (for a later call)."""
        for name in modules:
            importlib.import_module(name)

    def log_artifacts(self, out_dir: str) -> None:
        """Upload every file under ``out_dir``."""
        self._client.log_artifacts(self.run_id, out_dir)

    def log_pytorch_model(self, net: Any, name: str, input_example: Any) -> None:
        """``net`` as the MLflow model ``name`` of this run, pickled, requiring this torch."""
        import mlflow
        import mlflow.pytorch
        import torch

        mlflow.set_tracking_uri(self.uri)  # this process logs to one store only
        with mlflow.start_run(run_id=self.run_id):
            mlflow.pytorch.log_model(
                net,
                name=name,
                input_example=input_example,
                pip_requirements=[f"torch=={torch.__version__.split('+')[0]}"],  # no slow inference
                serialization_format="pickle",  # torch.export rejects the example batch
            )

    def end(self, status: str, error: str | None) -> None:
        """End the run ``status`` (tagged ``error`` if given); in a sweep, settle the parent."""
        if error is not None:
            with contextlib.suppress(Exception):  # the status matters more
                self._client.set_tag(self.run_id, "error", _cut(error, MAX_TAG_VAL_LENGTH))
        self._client.set_terminated(self.run_id, status)
        if self._sweep_id:
            _settle_parent(
                self._client, self._exp_id, self._sweep_id, self.run_id, self._parent, self._mine
            )
