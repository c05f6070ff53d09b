"""MLflow tracking of training jobs: one run per job, the runs of a sweep under one parent.

The only package that imports MLflow, and only inside functions: ``import pipeline.tracking``
is cheap and ``tracking=off`` never imports MLflow. A tracked job does not import it either:
its run is logged by a tracker process that :func:`tracked_run` starts beside it
(:mod:`~pipeline.tracking.tracker`), so MLflow's start-up (about 3 s) overlaps the job's work.

```python
check_tracking(cfg.tracking)                          # fail fast, before any work
with tracked_run(cfg.tracking, cfg) as tracker:       # FINISHED, or FAILED on an exception
    run(cfg)
    tracker.log_outputs(Path(cfg.out_dir))            # history, final metrics, artefacts
    tracker.log_pytorch_model(net, "q_net", example)  # a trained network, if any
```

**Sweeps.** Every run of a sweep carries the tag ``sweep_id``: ``tracking.sweep_id`` if set,
else the resolved ``hydra.sweep.dir`` of a Hydra multirun (the same string in every job,
also in Ray tasks, whose configs are built by the driver). The parent is an ordinary run in
the same experiment with the tags ``sweep_id`` and ``is_parent=true``; children point at it
with ``mlflow.parentRunId``, which is what the MLflow UI nests by. No process owns it: a job
searches for it and creates it if there is none. Two jobs that start together may both
create one; the *canonical* parent is the oldest one (by start time, then run id). A job
that created a parent which is not canonical deletes it, and every job looks up the
canonical parent again when it ends and re-points ``mlflow.parentRunId`` at it, so a sweep
ends with one parent however its jobs raced. Each ending job sets the parent FINISHED with
its own end time (the parent's status says nothing about the children's).

**Modules.** :mod:`~pipeline.tracking.settings` (the config group, URI checks, server
probe), :mod:`~pipeline.tracking.params` (config -> MLflow params),
:mod:`~pipeline.tracking.provenance` (git commit, Hydra job, the tags of every run),
:mod:`~pipeline.tracking.logger` (:class:`RunLogger`), :mod:`~pipeline.tracking.sweeps`
(the sweep parent), :mod:`~pipeline.tracking.store` (the SQLite init lock),
:mod:`~pipeline.tracking.run` (:func:`tracked_run`), :mod:`~pipeline.tracking.tracker` (the
tracker process and its pipe), :mod:`~pipeline.tracking.session` (what the tracker does with
MLflow: one run from start to end) and :mod:`~pipeline.tracking.lookup` (the run that wrote
an output directory, for the report's tables and the ``upstream.*`` tags).
"""

from pipeline.tracking.logger import RunLogger
from pipeline.tracking.lookup import run_link, stage_runs
from pipeline.tracking.params import (
    EXCLUDED_PARAMS,
    MAX_PARAM_VAL_LENGTH,
    MAX_TAG_VAL_LENGTH,
    TRUNCATED,
    flatten_config,
)
from pipeline.tracking.provenance import REPO_DIR, git_commit, hydra_job
from pipeline.tracking.run import tracked_run
from pipeline.tracking.session import CONFIG_ARTIFACT
from pipeline.tracking.settings import (
    CHECK_TIMEOUT_S,
    HTTP_ENV_DEFAULTS,
    SCHEMES,
    Settings,
    check_tracking,
)
from pipeline.tracking.tracker import TrackingError

__all__ = [
    "CHECK_TIMEOUT_S",
    "CONFIG_ARTIFACT",
    "EXCLUDED_PARAMS",
    "HTTP_ENV_DEFAULTS",
    "MAX_PARAM_VAL_LENGTH",
    "MAX_TAG_VAL_LENGTH",
    "REPO_DIR",
    "SCHEMES",
    "TRUNCATED",
    "RunLogger",
    "Settings",
    "TrackingError",
    "check_tracking",
    "flatten_config",
    "git_commit",
    "hydra_job",
    "run_link",
    "stage_runs",
    "tracked_run",
]
