"""One MLflow run around a training job: :func:`tracked_run`."""

from __future__ import annotations

import logging
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Any

from pipeline.tracking.logger import RunLogger
from pipeline.tracking.lookup import store_uri
from pipeline.tracking.params import _plain
from pipeline.tracking.provenance import _base_tags
from pipeline.tracking.settings import Settings, _limit_http_retries, check_tracking
from pipeline.tracking.tracker import Tracker, TrackingError

log = logging.getLogger(__package__)  # "pipeline.tracking", as before the split


@contextmanager
def tracked_run(
    tracking: Mapping[str, Any],
    config: Mapping[str, Any],
    tags: Mapping[str, str] | None = None,
    run_name: str | None = None,
) -> Iterator[RunLogger]:
    """One MLflow run around a training job; yields its :class:`RunLogger`.

    Checks the store (:func:`check_tracking`), then starts the tracker process (or takes
    the one a stage's command line started: :func:`~pipeline.tracking.tracker.prestart`)
    and yields at once: MLflow starts up in that process
    while the block runs. There, first, the runs into the same ``out_dir`` that a killed
    process left RUNNING are ended KILLED (:func:`~pipeline.tracking.session.end_stale_runs`);
    then the run is created with params (:func:`flatten_config` of ``config``), tags
    (``arena``, ``agent``, ``seed``, ``out_dir``, ``host``, ``pid``, ``git_commit``,
    ``git_dirty``, ``sweep_id`` and ``hydra_job_num`` in a sweep, then ``tags``) and
    ``config`` resolved as :data:`~pipeline.tracking.CONFIG_ARTIFACT`. At the end of the
    block this waits until the tracker has made every call and ended the run: FINISHED, or
    FAILED (KILLED on a ``BaseException`` such as KeyboardInterrupt or SIGTERM's
    :class:`~pipeline.runtime.lifecycle.Terminated`) with an ``error`` tag when the block
    raises; the exception propagates. With tracking off it yields a logger that does nothing,
    starts no process and imports nothing.

    A failure of the tracker (MLflow refused a call, the store went away, the process died)
    fails a block that succeeded with :class:`TrackingError` (one line; the run ends FAILED
    with the ``error`` tag ``tracking: ...`` if it can still be ended); when the block
    itself raised, it is logged as a warning and the block's exception propagates. Only a
    failure to end the run, once everything was logged, is a warning either way.

    Args:
        tracking: the ``tracking`` config group (``enabled``, ``uri``, ``experiment``,
            ``sweep_id``).
        config: the job's config (an OmegaConf node is resolved).
        tags: extra tags; they override the automatic ones.
        run_name: default ``<arena>-<agent>-seed<seed>``.

    Raises:
        ValueError: see :func:`check_tracking` (a deleted experiment among them).
        TrackingError: see above (also for an experiment deleted after the check).

    """
    s = Settings.from_mapping(tracking)
    if not s.enabled:
        yield RunLogger()
        return
    check_tracking(tracking)
    uri = store_uri(s)
    if not uri.startswith("sqlite:"):
        _limit_http_retries()  # before the tracker starts: it inherits the environment
    plain = _plain(config)
    all_tags = _base_tags(plain, tags or {})
    sweep_id = s.sweep_id or all_tags.get("sweep_id")
    if sweep_id:
        all_tags["sweep_id"] = sweep_id
    if run_name is None and {"arena", "agent", "seed"} <= all_tags.keys():
        run_name = f"{all_tags['arena']}-{all_tags['agent']}-seed{all_tags['seed']}"
    settings = {"enabled": True, "uri": uri, "experiment": s.experiment, "sweep_id": sweep_id}
    tracker = Tracker(
        {"uri": uri, "tracking": settings, "config": plain, "tags": all_tags, "run_name": run_name}
    )
    try:
        yield RunLogger(tracker)
    except BaseException as e:
        status = "FAILED" if isinstance(e, Exception) else "KILLED"
        problem = _end(tracker, status, f"{type(e).__name__}: {e}", s.experiment)
        if problem is not None:  # the block's own exception matters more
            log.warning("tracking: MLflow run at %s is incomplete: %s", uri, problem)
        raise
    problem = _end(tracker, "FINISHED", None, s.experiment)
    if problem is not None:
        raise TrackingError(f"tracking: MLflow run at {uri} is incomplete: {problem}")


def _end(tracker: Tracker, status: str, error: str | None, experiment: str) -> str | None:
    """End the run and log how; returns the tracker's problem (a call that failed), if any."""
    problem, warning = tracker.end(status, error)
    run = tracker.known_run_id
    if warning is not None:
        log.warning("tracking: could not end MLflow run %s: %s", run, warning)
    elif problem is None:
        log.info("tracking: MLflow run %s in experiment %r: %s", run, experiment, status)
    return problem
