"""One MLflow run around a training job: :func:`tracked_run`."""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Any

from pipeline.io import process_ended
from pipeline.tracking.logger import RunLogger
from pipeline.tracking.lookup import store_uri
from pipeline.tracking.params import MAX_TAG_VAL_LENGTH, _cut, _plain, flatten_config
from pipeline.tracking.provenance import _base_tags
from pipeline.tracking.settings import Settings, _limit_http_retries, check_tracking
from pipeline.tracking.store import _init_lock
from pipeline.tracking.sweeps import _experiment_id, _parent_run, _settle_parent

log = logging.getLogger(__package__)  # "pipeline.tracking", as before the split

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


@contextmanager
def tracked_run(
    tracking: Mapping[str, Any],
    config: Mapping[str, Any],
    tags: Mapping[str, str] | None = None,
    run_name: str | None = None,
) -> Iterator[RunLogger]:
    """One MLflow run around a training job; yields its :class:`RunLogger`.

    First ends as KILLED the runs into the same ``out_dir`` that a killed process left
    RUNNING (:func:`end_stale_runs`). Logs at the start: params (:func:`flatten_config` of
    ``config``), tags (``arena``, ``agent``, ``seed``, ``out_dir``, ``host``, ``pid``,
    ``git_commit``, ``git_dirty``, ``sweep_id`` and ``hydra_job_num`` in a sweep, then
    ``tags``) and ``config`` resolved as :data:`CONFIG_ARTIFACT`. Ends the run FINISHED, or
    FAILED (KILLED on a ``BaseException`` such as KeyboardInterrupt or SIGTERM's
    :class:`~pipeline.stages.Terminated`) with an ``error`` tag when the block raises; the
    exception propagates.
    With tracking off it yields a logger that does nothing and imports nothing.

    Args:
        tracking: the ``tracking`` config group (``enabled``, ``uri``, ``experiment``,
            ``sweep_id``).
        config: the job's config (an OmegaConf node is resolved).
        tags: extra tags; they override the automatic ones.
        run_name: default ``<arena>-<agent>-seed<seed>``.

    Raises:
        ValueError: see :func:`check_tracking`, or the experiment is deleted.

    """
    s = Settings.from_mapping(tracking)
    if not s.enabled:
        yield RunLogger()
        return
    check_tracking(tracking)
    uri = store_uri(s)
    if not uri.startswith("sqlite:"):
        _limit_http_retries()
    from mlflow.entities import Param, RunStatus
    from mlflow.tracking import MlflowClient

    plain = _plain(config)
    all_tags = _base_tags(plain, tags or {})
    sweep_id = s.sweep_id or all_tags.get("sweep_id")
    with _init_lock(uri):  # the client creates the store (and a new database's tables)
        client = MlflowClient(tracking_uri=uri)
        exp_id = _experiment_id(client, s.experiment, uri)
        if "out_dir" in all_tags:
            end_stale_runs(client, exp_id, all_tags["out_dir"])
        parent = mine = ""
        if sweep_id:
            all_tags["sweep_id"] = sweep_id
            shared = {k: all_tags[k] for k in ("git_commit", "mlflow.user") if k in all_tags}
            parent, mine = _parent_run(client, exp_id, sweep_id, shared)
            all_tags["mlflow.parentRunId"] = parent
    if run_name is None and {"arena", "agent", "seed"} <= all_tags.keys():
        run_name = f"{all_tags['arena']}-{all_tags['agent']}-seed{all_tags['seed']}"
    run_id = client.create_run(exp_id, tags=all_tags, run_name=run_name).info.run_id
    status = RunStatus.to_string(RunStatus.FINISHED)
    try:
        params = flatten_config(plain)
        client.log_batch(run_id, params=[Param(k, v) for k, v in params.items()])
        client.log_dict(run_id, plain, CONFIG_ARTIFACT)
        log.info("tracking: MLflow run %s in experiment %r at %s", run_id, s.experiment, uri)
        yield RunLogger(client, run_id, uri)
    except BaseException as e:
        status = RunStatus.to_string(
            RunStatus.FAILED if isinstance(e, Exception) else RunStatus.KILLED
        )
        with contextlib.suppress(Exception):
            client.set_tag(run_id, "error", _cut(f"{type(e).__name__}: {e}", MAX_TAG_VAL_LENGTH))
        raise
    finally:
        try:
            client.set_terminated(run_id, status)
            if sweep_id:
                _settle_parent(client, exp_id, sweep_id, run_id, parent, mine)
        except Exception as e:  # don't hide the job's own exception
            log.warning("tracking: could not end MLflow run %s: %s", run_id, e)
