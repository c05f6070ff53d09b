"""The ``tracking`` config group: its settings, the URI checks and the server probe."""

from __future__ import annotations

import contextlib
import json
import os
import sqlite3
import urllib.error
import urllib.request
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import quote, urlsplit

#: URI schemes a job may log to: a local SQLite file or an MLflow tracking server.
SCHEMES = ("sqlite", "http", "https")
#: Seconds the start-up check waits for a tracking server's answer to :data:`PROBE`.
CHECK_TIMEOUT_S = 3.0
#: The start-up check's request: a real API call, not ``/health``. MLflow 3 servers check the
#: Host header of every request except ``/health`` and ``/version`` (DNS-rebinding
#: protection: by default only localhost and private IPs), so a server reached by a name such
#: as ``http://mlflow:5000`` answers ``/health`` and refuses the first logging call with 403.
PROBE = "/api/2.0/mlflow/experiments/search?max_results=1"
#: The experiment lookup of the start-up check (a deleted experiment is refused before work).
GET_BY_NAME = "/api/2.0/mlflow/experiments/get-by-name?experiment_name="
#: The body of MLflow's 403 for a Host it does not allow (mlflow.server.security_utils).
INVALID_HOST = b"Invalid Host header"
#: Defaults for MLflow's HTTP client (the user's environment wins). MLflow's own defaults
#: (7 retries, backoff factor 2, 120 s timeout) turn a server that dies mid-job into
#: minutes of waiting; these give up after about 10 s of connection errors.
HTTP_ENV_DEFAULTS = {
    "MLFLOW_HTTP_REQUEST_MAX_RETRIES": "3",
    "MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR": "1",
    "MLFLOW_HTTP_REQUEST_TIMEOUT": "60",
}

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


def deleted_experiment(name: str, uri: str, experiment_id: str) -> str:
    """The one line for a deleted experiment, with the command that restores it."""
    return (
        f"MLflow experiment {name!r} in {uri} is deleted: restore it (mlflow experiments "
        f"restore --experiment-id {experiment_id}) or set tracking.experiment"
    )


def _deleted_id(s: Settings) -> str | None:
    """The id of experiment ``s.experiment`` if the store holds it deleted, else None.

    Read without MLflow, before any work: SQLite read-only (MLflow's ``experiments``
    table), a server through ``experiments/get-by-name``. Anything unexpected (no database
    yet, no such table, an error answer) is None: MLflow decides later, in the tracker.
    """
    try:
        if s.uri.startswith("sqlite:"):
            path = _sqlite_path(s.uri)
            if not path.is_file():
                return None
            query = "SELECT experiment_id, lifecycle_stage FROM experiments WHERE name = ?"
            db = sqlite3.connect(f"{path.as_uri()}?mode=ro", uri=True, timeout=2.0)
            with contextlib.closing(db):
                row = db.execute(query, (s.experiment,)).fetchone()
            return str(row[0]) if row and row[1] == "deleted" else None
        url = f"{s.uri.rstrip('/')}{GET_BY_NAME}{quote(s.experiment)}"
        with urllib.request.urlopen(url, timeout=CHECK_TIMEOUT_S) as response:
            exp = json.loads(response.read())["experiment"]
        return str(exp["experiment_id"]) if exp.get("lifecycle_stage") == "deleted" else None
    except (OSError, ValueError, KeyError, sqlite3.Error):
        return None


def _sqlite_path(uri: str) -> Path:
    """The database file of a ``sqlite:///PATH`` URI (relative paths: from the cwd)."""
    return Path(os.path.abspath(uri[len("sqlite:///") :]))


def check_tracking(tracking: Mapping[str, Any]) -> None:
    """Fail fast, before any work, if runs cannot be logged where ``tracking`` says.

    Checks the URI scheme, that a SQLite file's directory exists, and that a tracking
    server answers ``GET <uri>`` + :data:`PROBE` within :data:`CHECK_TIMEOUT_S` and accepts
    the Host of ``uri``, and that the store does not hold ``tracking.experiment`` deleted
    (:func:`_deleted_id`). A server asking for credentials (401) passes: MLflow's client
    sends ``MLFLOW_TRACKING_USERNAME``/``_PASSWORD`` or ``_TOKEN`` itself. Does nothing when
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
    else:
        _probe_server(s)
    deleted = _deleted_id(s)
    if deleted is not None:
        raise ValueError(deleted_experiment(s.experiment, s.uri, deleted))


def _probe_server(s: Settings) -> None:
    """Refuse a server that does not answer :data:`PROBE` as an MLflow server would."""
    url = f"{s.uri.rstrip('/')}{PROBE}"
    try:
        with urllib.request.urlopen(url, timeout=CHECK_TIMEOUT_S) as response:
            response.read(64)
    except urllib.error.HTTPError as e:
        if e.code == 401:
            return
        if e.code == 403 and INVALID_HOST in e.read(200):
            host = urlsplit(s.uri).netloc.rpartition("@")[2]
            raise ValueError(
                f"tracking server {s.uri} rejects the Host header {host!r} (HTTP 403 Invalid "
                f"Host header; MLflow allows only localhost and private IPs by default): start "
                f"it with --allowed-hosts {host} (or MLFLOW_SERVER_ALLOWED_HOSTS={host})"
            ) from None
        raise ValueError(
            f"tracking server {s.uri} answers GET {PROBE} with HTTP {e.code} (is it an "
            f"MLflow server?): {_FIX}"
        ) from None
    except (OSError, ValueError) as e:  # URLError, refused, timeout, bad host
        reason = getattr(e, "reason", e)
        raise ValueError(f"tracking server {s.uri} is not reachable ({reason}): {_FIX}") from None


def _limit_http_retries() -> None:
    for key, value in HTTP_ENV_DEFAULTS.items():
        os.environ.setdefault(key, value)
