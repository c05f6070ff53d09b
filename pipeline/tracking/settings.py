"""The ``tracking`` config group: its settings, the URI checks and the server probe."""

from __future__ import annotations

import contextlib
import http.client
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
#: The tables the start-up check reads in a SQLite store: MLflow's schema version (alembic)
#: and its experiments.
MLFLOW_TABLES = ("alembic_version", "experiments")
#: Bytes of a server's answer the start-up check reads.
MAX_ANSWER = 65536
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

    Opens the store for real, without MLflow, before any work. SQLite: read-only, through
    SQL, MLflow's tables :data:`MLFLOW_TABLES` (a missing or empty database is a new store,
    whose tables MLflow creates). A server: ``experiments/get-by-name``, which must answer
    as MLflow does, with an ``experiment`` object or MLflow's ``error_code``
    ``RESOURCE_DOES_NOT_EXIST`` (an experiment MLflow creates later); a 401 or 403 (a login)
    is MLflow's to handle.

    Raises:
        ValueError: one line, for a file that is not an SQLite database, or not MLflow's
            (corrupt, truncated, another program's), or a server that does not answer as
            MLflow.

    """
    if s.uri.startswith("sqlite:"):
        return _sqlite_deleted_id(s)
    url = f"{s.uri.rstrip('/')}{GET_BY_NAME}{quote(s.experiment)}"
    try:
        with urllib.request.urlopen(url, timeout=CHECK_TIMEOUT_S) as response:
            status, body = response.status, response.read(MAX_ANSWER)
    except urllib.error.HTTPError as e:
        if e.code in (401, 403):
            return None
        status, body = e.code, e.read(MAX_ANSWER)
    except (OSError, ValueError, http.client.HTTPException) as e:
        reason = getattr(e, "reason", e)
        raise ValueError(f"tracking server {s.uri} is not reachable ({reason}): {_FIX}") from None
    try:
        answer = json.loads(body)
    except ValueError:
        answer = None
    found = answer.get("experiment") if isinstance(answer, dict) else None
    code = answer.get("error_code") if isinstance(answer, dict) else None
    if status == 200 and isinstance(found, dict) and "experiment_id" in found:
        return str(found["experiment_id"]) if found.get("lifecycle_stage") == "deleted" else None
    if status == 404 and code == "RESOURCE_DOES_NOT_EXIST":
        return None
    if isinstance(code, str):
        message = " ".join(str(answer.get("message", "")).split())[:200]
        raise ValueError(
            f"tracking server {s.uri} answers GET {GET_BY_NAME}{quote(s.experiment)} with HTTP "
            f"{status} {code}: {message}"
        )
    raise ValueError(
        f"tracking server {s.uri} answers GET {GET_BY_NAME}{quote(s.experiment)} with HTTP "
        f"{status} {body[:60]!r}, neither an experiment nor an MLflow error_code: is it an "
        f"MLflow server? {_FIX}"
    )


def _sqlite_deleted_id(s: Settings) -> str | None:
    """:func:`_deleted_id` of a SQLite store (see there)."""
    path = _sqlite_path(s.uri)
    if not path.is_file() or path.stat().st_size == 0:
        return None  # a new store
    query = "SELECT experiment_id, lifecycle_stage FROM experiments WHERE name = ?"
    try:
        with path.open("rb") as f:
            if not _shared_lock(f):
                return None  # another job's MLflow is opening it (creating its tables?)
            db = sqlite3.connect(f"{path.as_uri()}?mode=ro", uri=True, timeout=2.0)
            with contextlib.closing(db):
                tables = {row[0] for row in db.execute("SELECT name FROM sqlite_master")}
                if not tables:
                    return None  # an empty database: MLflow creates its tables
                missing = [t for t in MLFLOW_TABLES if t not in tables]
                if missing:
                    raise ValueError(
                        f"tracking.uri {s.uri!r}: {path} is an SQLite database but not "
                        f"MLflow's (no {' or '.join(missing)} table): point tracking.uri at "
                        "MLflow's database or at a new file"
                    )
                db.execute("SELECT version_num FROM alembic_version").fetchall()
                row = db.execute(query, (s.experiment,)).fetchone()
    except (sqlite3.Error, OSError) as e:
        raise ValueError(
            f"tracking.uri {s.uri!r}: {path} is not a readable MLflow database ({e}): a "
            "corrupt or truncated file? Restore it from a backup, or point tracking.uri at a "
            "new file"
        ) from None
    return str(row[0]) if row and row[1] == "deleted" else None


def _shared_lock(f: Any) -> bool:
    """Take a shared ``flock`` on ``f``, waiting up to :data:`CHECK_TIMEOUT_S`; whether taken.

    A job's tracker holds it exclusively while its MLflow opens the store
    (:func:`~pipeline.tracking.store._init_lock`): a database whose tables are being
    created is not read half-made.
    """
    import fcntl
    import time

    deadline = time.monotonic() + CHECK_TIMEOUT_S
    while True:
        try:
            fcntl.flock(f, fcntl.LOCK_SH | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.05)


def _sqlite_path(uri: str) -> Path:
    """The database file of a ``sqlite:///PATH`` URI (relative paths: from the cwd)."""
    return Path(os.path.abspath(uri[len("sqlite:///") :]))


def check_tracking(tracking: Mapping[str, Any]) -> None:
    """Fail fast, before any work, if runs cannot be logged where ``tracking`` says.

    Checks the URI scheme, that a SQLite file's directory exists, and that a tracking
    server answers ``GET <uri>`` + :data:`PROBE` within :data:`CHECK_TIMEOUT_S` and accepts
    the Host of ``uri``, that the store is MLflow's (a SQLite file read through SQL, a
    server's answer to ``experiments/get-by-name``) and does not hold
    ``tracking.experiment`` deleted (:func:`_deleted_id`). A server asking for credentials
    (401) passes: MLflow's client sends ``MLFLOW_TRACKING_USERNAME``/``_PASSWORD`` or
    ``_TOKEN`` itself. Does nothing when tracking is off. Does not import MLflow.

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
