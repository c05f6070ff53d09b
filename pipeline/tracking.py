"""MLflow tracking of training jobs: one run per job, the runs of a sweep under one parent.

The only module that imports MLflow, and only inside functions: ``import pipeline.tracking``
is cheap and ``tracking=off`` never imports MLflow.

```python
check_tracking(cfg.tracking)                          # fail fast, before any work
with tracked_run(cfg.tracking, cfg) as tracker:       # FINISHED, or FAILED on an exception
    run(cfg)
    tracker.log_outputs(Path(cfg.out_dir))            # history, final metrics, artefacts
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
"""

from __future__ import annotations

import contextlib
import csv
import getpass
import json
import logging
import math
import os
import re
import subprocess
import time
import urllib.error
import urllib.request
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

log = logging.getLogger(__name__)

#: The repository whose ``git rev-parse HEAD`` tags every run.
REPO_DIR = Path(__file__).resolve().parents[1]
#: URI schemes a job may log to: a local SQLite file or an MLflow tracking server.
SCHEMES = ("sqlite", "http", "https")
#: Seconds the start-up check waits for a tracking server's ``/health``.
CHECK_TIMEOUT_S = 3.0
#: MLflow's own limits (``mlflow.utils.validation``; copied: importing it imports MLflow).
MAX_PARAM_VAL_LENGTH = 6000
MAX_TAG_VAL_LENGTH = 8000
#: Defaults for MLflow's HTTP client (the user's environment wins). MLflow's own defaults
#: (7 retries, backoff factor 2, 120 s timeout) turn a server that dies mid-job into
#: minutes of waiting; these give up after about 10 s of connection errors.
HTTP_ENV_DEFAULTS = {
    "MLFLOW_HTTP_REQUEST_MAX_RETRIES": "3",
    "MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR": "1",
    "MLFLOW_HTTP_REQUEST_TIMEOUT": "60",
}
#: Top-level config keys that are not logged as params (where to log is not a parameter).
EXCLUDED_PARAMS = ("tracking", "hydra")
#: A DQN run's network file (pipeline.agents.dqn.Q_NET) and its MLflow model name.
Q_NET_FILE = "q_net.pt"
Q_NET_MODEL = "q_net"
#: The resolved config, as an artefact of every run.
CONFIG_ARTIFACT = "resolved_config.yaml"
TRUNCATED = "...[truncated]"

_FIX = (
    "start it (mlflow server --backend-store-uri sqlite:///mlflow.db --host 127.0.0.1 "
    "--port 5000) or log to a local file with tracking=local (or not at all: tracking=off)"
)


@dataclass(frozen=True)
class Settings:
    """The ``tracking`` config group, validated."""

    enabled: bool
    uri: str
    experiment: str
    sweep_id: str | None

    @classmethod
    def from_mapping(cls, tracking: Mapping[str, Any]) -> Settings:
        """Read ``enabled``, ``uri``, ``experiment`` and ``sweep_id`` (config or dict)."""
        enabled = bool(tracking.get("enabled", False))
        uri = str(tracking.get("uri") or "")
        experiment = str(tracking.get("experiment") or "")
        sweep_id = tracking.get("sweep_id")
        return cls(enabled, uri, experiment, None if sweep_id is None else str(sweep_id))


def _sqlite_path(uri: str) -> Path:
    """The database file of a ``sqlite:///PATH`` URI (relative paths: from the cwd)."""
    return Path(os.path.abspath(uri[len("sqlite:///") :]))


def check_tracking(tracking: Mapping[str, Any]) -> None:
    """Fail fast, before any work, if runs cannot be logged where ``tracking`` says.

    Checks the URI scheme, that a SQLite file's directory exists, and that a tracking
    server answers ``GET <uri>/health`` within :data:`CHECK_TIMEOUT_S`. Does nothing when
    tracking is off. Does not import MLflow.

    Raises:
        ValueError: one line naming the URI and the fix.

    """
    s = Settings.from_mapping(tracking)
    if not s.enabled:
        return
    if not s.experiment:
        raise ValueError("tracking.experiment is empty: name the MLflow experiment to log to")
    if s.sweep_id is not None and ("'" in s.sweep_id or not s.sweep_id.strip()):
        raise ValueError(f"tracking.sweep_id {s.sweep_id!r}: must be non-empty, without quotes")
    scheme = urlsplit(s.uri).scheme
    if scheme not in SCHEMES:
        raise ValueError(
            f"tracking.uri {s.uri!r}: unsupported scheme {scheme!r}; use sqlite:///PATH.db "
            "(tracking=local), http(s)://HOST:PORT of an mlflow server, or tracking=off"
        )
    if scheme == "sqlite":
        if not s.uri.startswith("sqlite:///") or not s.uri[len("sqlite:///") :]:
            raise ValueError(f"tracking.uri {s.uri!r}: write a file path, e.g. sqlite:///mlflow.db")
        folder = _sqlite_path(s.uri).parent
        if not folder.is_dir():
            raise ValueError(
                f"tracking.uri {s.uri!r}: directory {folder} does not exist; create it or "
                "point tracking.uri elsewhere"
            )
        return
    url = f"{s.uri.rstrip('/')}/health"
    try:
        with urllib.request.urlopen(url, timeout=CHECK_TIMEOUT_S) as response:
            response.read(64)
    except urllib.error.HTTPError as e:
        raise ValueError(
            f"tracking server {s.uri} answers GET /health with HTTP {e.code} (is it an MLflow "
            f"server?): {_FIX}"
        ) from None
    except (OSError, ValueError) as e:  # URLError, refused, timeout, bad host
        reason = getattr(e, "reason", e)
        raise ValueError(f"tracking server {s.uri} is not reachable ({reason}): {_FIX}") from None


def flatten_config(
    config: Mapping[str, Any], exclude: Iterable[str] = EXCLUDED_PARAMS
) -> dict[str, str]:
    """MLflow params from a nested config: dotted keys, string values.

    Lists become JSON (``arena.cylinders`` -> ``[{"centre": [0.9, 1.5], ...}]``), an empty
    mapping ``{}``, other values ``str()``. Values longer than MLflow's 6000-character limit
    are cut and end in :data:`TRUNCATED`. Top-level keys in ``exclude`` are skipped.
    """
    out: dict[str, str] = {}

    def walk(node: Mapping[str, Any], prefix: str) -> None:
        for key, value in node.items():
            name = f"{prefix}{key}"
            if isinstance(value, Mapping) and value:
                walk(value, f"{name}.")
            elif isinstance(value, (list, tuple, Mapping)):
                out[name] = json.dumps(value, default=str)
            else:
                out[name] = str(value)

    skip = set(exclude)
    walk({k: v for k, v in _plain(config).items() if k not in skip}, "")
    return {k: _cut(v, MAX_PARAM_VAL_LENGTH) for k, v in out.items()}


def _cut(value: str, limit: int) -> str:
    return value if len(value) <= limit else value[: limit - len(TRUNCATED)] + TRUNCATED


def _plain(config: Mapping[str, Any]) -> dict[str, Any]:
    """A resolved plain-dict copy of a config (an OmegaConf node or a mapping)."""
    if type(config).__module__.startswith("omegaconf"):
        from omegaconf import OmegaConf

        return OmegaConf.to_container(config, resolve=True)  # type: ignore[return-value]
    return dict(config)


def git_commit(repo: Path = REPO_DIR) -> tuple[str | None, bool | None]:
    """``(HEAD commit, working tree has uncommitted changes)`` of ``repo``; Nones if unknown."""

    def git(*args: str) -> str:
        return subprocess.run(
            ["git", *args], cwd=repo, capture_output=True, text=True, timeout=5, check=True
        ).stdout.strip()

    try:
        commit = git("rev-parse", "HEAD")
    except (OSError, subprocess.SubprocessError):
        return None, None
    try:
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        dirty = None
    return commit, dirty


def hydra_job() -> dict[str, str]:
    """``sweep_id`` (the resolved ``hydra.sweep.dir``) and ``hydra_job_num`` of a multirun job.

    Empty outside Hydra and for single runs.
    """
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode
    except ImportError:
        return {}
    if not HydraConfig.initialized():
        return {}
    hc = HydraConfig.get()
    if hc.mode != RunMode.MULTIRUN:
        return {}
    return {"sweep_id": str(hc.sweep.dir).replace("'", "_"), "hydra_job_num": str(hc.job.num)}


def _finite(value: Any) -> float | None:
    """``value`` as a float if it is a finite number, else None (not logged)."""
    if isinstance(value, (int, float)) or type(value).__module__ == "numpy":
        try:
            x = float(value)
        except (TypeError, ValueError):
            return None
        return x if math.isfinite(x) else None
    return None


class RunLogger:
    """Logs to one MLflow run; with no run (tracking off) every method does nothing.

    Attributes:
        run_id: the MLflow run id, None when tracking is off.

    """

    def __init__(self, client: Any = None, run_id: str | None = None, uri: str = "") -> None:
        self._client = client
        self.run_id = run_id
        self._uri = uri
        self._last_step = 0
        self._last_ms = 0

    @property
    def enabled(self) -> bool:
        """Whether anything is logged."""
        return self.run_id is not None

    def _now_ms(self) -> int:
        # strictly increasing, so values logged later win ties at the same step
        self._last_ms = max(int(time.time() * 1000), self._last_ms + 1)
        return self._last_ms

    def _log(self, points: Iterable[tuple[str, Any, int]]) -> None:
        from mlflow.entities import Metric

        ms = self._now_ms()
        metrics = [
            Metric(key, x, ms, step)
            for key, value, step in points
            if (x := _finite(value)) is not None
        ]
        self._client.log_batch(self.run_id, metrics=metrics)  # chunked by MLflow (1000 per call)

    def log_history(self, history: Iterable[Mapping[str, Any]]) -> None:
        """Log metrics over time: each row has ``step`` and metric values, in a few requests.

        Non-finite values (e.g. ``train/greedy_success_rate`` before the first selection)
        are not logged.

        Raises:
            ValueError: if a row has no ``step``.

        """
        if not self.enabled:
            return
        points = []
        for i, row in enumerate(history):
            if row.get("step") is None or row["step"] == "":
                raise ValueError(f"history row {i} has no 'step': {dict(row)}")
            step = int(float(row["step"]))
            self._last_step = max(self._last_step, step)
            points += [(k, _number(v), step) for k, v in row.items() if k != "step"]
        self._log(points)

    def log_metrics(self, metrics: Mapping[str, Any], step: int | None = None) -> None:
        """Log final metrics at ``step`` (default: the last step of the logged history, or 0).

        Non-finite and non-numeric values are not logged.
        """
        if not self.enabled:
            return
        at = self._last_step if step is None else int(step)
        self._log((k, v, at) for k, v in metrics.items())

    def log_artifacts(self, out_dir: Path | str) -> None:
        """Upload every file under ``out_dir`` (subfolders such as ``.hydra/`` included).

        Raises:
            FileNotFoundError: if ``out_dir`` is not a directory.

        """
        if not self.enabled:
            return
        if not Path(out_dir).is_dir():
            raise FileNotFoundError(f"output directory {out_dir} not found: nothing to upload")
        self._client.log_artifacts(self.run_id, str(out_dir))

    def log_outputs(self, out_dir: Path | str, metrics_file: str | None = "metrics.json") -> None:
        """Log what a stage wrote to ``out_dir``.

        The history from ``learning_curve.csv``, the final metrics from ``metrics_file``
        (flat JSON, at the history's last step; None: no such file) and every file as an
        artefact. Missing files are skipped.
        A DQN's ``q_net.pt`` is also logged as an MLflow model (:meth:`log_q_net`).
        """
        if not self.enabled:
            return
        out = Path(out_dir)
        curve = out / "learning_curve.csv"
        if curve.is_file():
            with curve.open(newline="") as f:
                self.log_history(list(csv.DictReader(f)))
        final = out / metrics_file if metrics_file else None
        if final is not None and final.is_file():
            self.log_metrics(json.loads(final.read_text()))
        self.log_artifacts(out)
        if (out / Q_NET_FILE).is_file():
            self.log_q_net(out)

    def log_q_net(self, train_dir: Path | str) -> None:
        """Log the Q-network of ``train_dir/q_net.pt`` with ``mlflow.pytorch.log_model``.

        The model (name :data:`Q_NET_MODEL`) maps normalised observations (n, 11) float32 to
        Q-values (n, n_actions); its input example is the observation "light 2 m straight
        ahead, nothing in sensor range" after the run's observation transform.
        """
        if not self.enabled:
            return
        import mlflow
        import mlflow.pytorch
        import numpy as np

        from pipeline.agents.dqn import load_q_net
        from pipeline.arena.torchrl_env import ObsTransform

        net, meta = load_q_net(train_dir)
        transform = ObsTransform.from_dict(meta["obs_transform"])
        raw = np.array([[2.0, 0.0] + [transform.sensor_range] * transform.n_sensors])
        with _mlflow_uri(mlflow, self._uri), mlflow.start_run(run_id=self.run_id):
            mlflow.pytorch.log_model(
                net,
                name=Q_NET_MODEL,
                input_example=transform(raw),
                pip_requirements=[f"torch=={_torch_version()}"],  # no slow inference
                serialization_format="pickle",  # torch.export rejects the example batch
            )


@contextmanager
def _mlflow_uri(mlflow: Any, uri: str) -> Iterator[None]:
    """MLflow's fluent API on ``uri`` for a block, then as it was.

    ``mlflow.set_tracking_uri`` also sets ``MLFLOW_TRACKING_URI`` in this process's
    environment, which ``conf/tracking/local.yaml`` reads: left set, it would send the next
    job of a sweep in this process to this job's store.
    """
    before = os.environ.get("MLFLOW_TRACKING_URI")
    mlflow.set_tracking_uri(uri)
    try:
        yield
    finally:
        mlflow.set_tracking_uri(before)  # None unsets the variable again


def _torch_version() -> str:
    import torch

    return torch.__version__.split("+")[0]


def _number(text: Any) -> Any:
    """A CSV cell as a float (``nan`` included), other values unchanged."""
    if isinstance(text, str):
        try:
            return float(text)
        except ValueError:
            return None
    return text


def _limit_http_retries() -> None:
    for key, value in HTTP_ENV_DEFAULTS.items():
        os.environ.setdefault(key, value)


@contextmanager
def _init_lock(uri: str) -> Iterator[None]:
    """Serialise opening a SQLite store (and finding or creating a sweep parent) across jobs.

    MLflow creates the tables of a new database on first use; two jobs of a parallel sweep
    doing it at once corrupt the migration. An exclusive ``flock`` on the database file
    (which SQLite's own ``fcntl`` locks ignore) makes the others wait. Nothing for a server.
    """
    if not uri.startswith("sqlite:///"):
        yield
        return
    import fcntl

    with _sqlite_path(uri).open("ab") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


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
        raise ValueError(
            f"MLflow experiment {name!r} in {uri} is deleted: restore it (mlflow experiments "
            f"restore --experiment-id {exp.experiment_id}) or set tracking.experiment"
        )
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


def _base_tags(config: Mapping[str, Any], extra: Mapping[str, str]) -> dict[str, str]:
    tags: dict[str, str] = {}
    for key in ("arena", "agent"):
        node = config.get(key)
        if isinstance(node, Mapping) and node.get("name") is not None:
            tags[key] = str(node["name"])
    if config.get("seed") is not None:
        tags["seed"] = str(config["seed"])
    if config.get("out_dir") is not None:
        tags["out_dir"] = os.path.abspath(str(config["out_dir"]))
    commit, dirty = git_commit()
    if commit:
        tags["git_commit"] = tags["mlflow.source.git.commit"] = commit
    if dirty is not None:
        tags["git_dirty"] = str(dirty).lower()
    with contextlib.suppress(Exception):
        tags["mlflow.user"] = getpass.getuser()
    tags.update(hydra_job())
    tags.update({str(k): str(v) for k, v in extra.items()})
    return {k: _cut(v, MAX_TAG_VAL_LENGTH) for k, v in tags.items()}


@contextmanager
def tracked_run(
    tracking: Mapping[str, Any],
    config: Mapping[str, Any],
    tags: Mapping[str, str] | None = None,
    run_name: str | None = None,
) -> Iterator[RunLogger]:
    """One MLflow run around a training job; yields its :class:`RunLogger`.

    Logs at the start: params (:func:`flatten_config` of ``config``), tags (``arena``,
    ``agent``, ``seed``, ``out_dir``, ``git_commit``, ``git_dirty``, ``sweep_id`` and
    ``hydra_job_num`` in a sweep, then ``tags``) and ``config`` resolved as
    :data:`CONFIG_ARTIFACT`. Ends the run FINISHED, or FAILED (KILLED on e.g.
    KeyboardInterrupt) with an ``error`` tag when the block raises; the exception propagates.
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
    uri = f"sqlite:///{_sqlite_path(s.uri)}" if s.uri.startswith("sqlite:///") else s.uri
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
