"""The tracking start check opens the store for real: a store that is not MLflow's is refused.

A corrupt or truncated ``mlflow.db`` and an HTTP server that is not MLflow's are one line
before any work (``check_tracking``), not a failure once the stage has trained.
"""

import http.server
import os
import resource
import sqlite3
import threading
import time
from contextlib import contextmanager

import pytest
from support import run_module

from pipeline.tracking import check_tracking


@pytest.fixture(scope="module")
def real_db(tmp_path_factory):
    """A real MLflow database, its tables made by MLflow."""
    from mlflow.tracking import MlflowClient

    path = tmp_path_factory.mktemp("real") / "mlflow.db"
    MlflowClient(tracking_uri=f"sqlite:///{path}").search_experiments()
    return path


@contextmanager
def answering(status, body, search=(200, b"{}")):
    """A tiny HTTP server on 127.0.0.1 giving every request one answer; its URI.

    ``experiments/search`` (the check's first request) gets ``search``, the others
    ``(status, body)``.
    """

    class Same(http.server.BaseHTTPRequestHandler):
        def do_GET(self):  # noqa: N802  (http.server's name)
            self.rfile.read(int(self.headers.get("Content-Length") or 0))
            code, text = search if "/experiments/search" in self.path else (status, body)
            self.send_response(code)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(text)))
            self.end_headers()
            self.wfile.write(text)

        def do_POST(self):  # noqa: N802
            self.do_GET()

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Same)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


def tracking(uri):
    return {"enabled": True, "uri": uri, "experiment": "e", "sweep_id": None}


def truncated(real_db, tmp_path):
    path = tmp_path / "mlflow.db"
    path.write_bytes(real_db.read_bytes()[:100])
    return path


def garbage(tmp_path):
    path = tmp_path / "mlflow.db"
    path.write_bytes(bytes(range(256)) * 16)
    return path


def contention():
    """How many times slower than alone a process runs now (the load over the cores)."""
    return max(1.0, os.getloadavg()[0] / (os.cpu_count() or 1))


def refused_train(tmp_path, uri):
    """The smoke train stage logging to ``uri``: its last line, wall and CPU time."""
    out = tmp_path / "out"
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0, cpu0 = time.perf_counter(), usage.ru_utime + usage.ru_stime
    proc = run_module(
        "pipeline.stages.train", "experiment=smoke", f"tracking.uri={uri}", f"out_dir={out}",
        cwd=tmp_path,
    )  # fmt: skip
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    elapsed, cpu = time.perf_counter() - t0, usage.ru_utime + usage.ru_stime - cpu0
    print(f"refused in {elapsed:.2f} s ({cpu:.2f} s CPU): {uri}")
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    assert "training obstacles/" not in proc.stderr and not out.exists()  # nothing trained
    assert cpu < 10 and elapsed < 10 * contention(), (elapsed, cpu)
    return proc.stderr.strip().splitlines()[-1]


@pytest.mark.parametrize("make", ["truncated", "garbage"])
def test_cli_a_corrupt_sqlite_store_is_refused_before_any_work(real_db, tmp_path, make):
    path = truncated(real_db, tmp_path) if make == "truncated" else garbage(tmp_path)
    before = path.read_bytes()
    uri = f"sqlite:///{path}"
    line = refused_train(tmp_path, uri)
    why = "database disk image is malformed" if make == "truncated" else "file is not a database"
    assert line == (
        f"error: tracking.uri {uri!r}: {path} is not a readable MLflow database ({why}): a "
        "corrupt or truncated file? Restore it from a backup, or point tracking.uri at a new file"
    )
    assert path.read_bytes() == before  # read only


def test_cli_a_server_that_answers_empty_json_is_refused_before_any_work(tmp_path):
    with answering(200, b"{}") as uri:
        line = refused_train(tmp_path, uri)
    assert line.startswith(
        f"error: tracking server {uri} answers GET /api/2.0/mlflow/experiments/get-by-name?"
        "experiment_name=urf-smoke with HTTP 200 b'{}', neither an experiment nor an MLflow "
        "error_code: is it an MLflow server?"
    )


@pytest.mark.parametrize(
    ("status", "body", "message"),
    [
        (200, b"{}", "with HTTP 200 b'{}', neither an experiment nor an MLflow error_code"),
        (200, b"<html>hello</html>", "with HTTP 200 b'<html>hello</html>', neither"),
        (200, b'{"experiment": []}', "neither an experiment nor an MLflow error_code"),
        (404, b"<html>Not Found</html>", "with HTTP 404 b'<html>Not Found</html>', neither"),
        (500, b'{"error_code": "INTERNAL_ERROR", "message": "db\\nbroken"}', "INTERNAL_ERROR: db"),
    ],
)
def test_a_server_whose_answers_are_not_mlflow_s_is_refused(status, body, message):
    with answering(status, body) as uri:
        t0 = time.perf_counter()
        with pytest.raises(
            ValueError, match="answers GET /api/2.0/mlflow/experiments/get-by-"
        ) as e:
            check_tracking(tracking(uri))
        assert time.perf_counter() - t0 < 5
    assert message in str(e.value) and "\n" not in str(e.value)


def test_a_server_answering_as_mlflow_passes():
    missing = b'{"error_code": "RESOURCE_DOES_NOT_EXIST", "message": "No experiment named e"}'
    with answering(404, missing) as uri:
        check_tracking(tracking(uri))  # MLflow creates it later
    found = b'{"experiment": {"experiment_id": "7", "name": "e", "lifecycle_stage": "%s"}}'
    with answering(200, found % b"active") as uri:
        check_tracking(tracking(uri))
    with (
        answering(200, found % b"deleted") as uri,
        pytest.raises(ValueError, match="is deleted: restore it .*--experiment-id 7"),
    ):
        check_tracking(tracking(uri))


def test_sqlite_stores_mlflow_can_open_pass_and_others_are_refused(real_db, tmp_path):
    check_tracking(tracking(f"sqlite:///{real_db}"))  # MLflow's
    (tmp_path / "empty.db").write_bytes(b"")  # a new store: MLflow makes its tables
    check_tracking(tracking(f"sqlite:///{tmp_path / 'empty.db'}"))
    sqlite3.connect(tmp_path / "blank.db").close()
    check_tracking(tracking(f"sqlite:///{tmp_path / 'blank.db'}"))
    check_tracking(tracking(f"sqlite:///{tmp_path / 'new.db'}"))
    assert not (tmp_path / "new.db").exists()
    with sqlite3.connect(tmp_path / "other.db") as db:
        db.execute("CREATE TABLE notes (text)")
    with pytest.raises(ValueError, match=r"is an SQLite database but not MLflow's \(no "):
        check_tracking(tracking(f"sqlite:///{tmp_path / 'other.db'}"))
    half = tmp_path / "half.db"
    half.write_bytes(real_db.read_bytes()[: real_db.stat().st_size // 2])
    with pytest.raises(ValueError, match="not a readable MLflow database"):
        check_tracking(tracking(f"sqlite:///{half}"))


def test_a_database_being_created_by_another_job_is_not_read_half_made(real_db, tmp_path):
    """While a tracker holds the init lock (MLflow making the tables), the check waits."""
    import fcntl

    path = tmp_path / "mlflow.db"
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE experiments (experiment_id, name, lifecycle_stage)")  # no alembic
    with path.open("ab") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        t0 = time.perf_counter()
        check_tracking(tracking(f"sqlite:///{path}"))  # gives up waiting: MLflow decides
        assert 2.5 < time.perf_counter() - t0 < 6
    with pytest.raises(ValueError, match="not MLflow's"):
        check_tracking(tracking(f"sqlite:///{path}"))


def test_the_deleted_check_still_reads_a_real_store(real_db, tmp_path):
    path = tmp_path / "mlflow.db"
    path.write_bytes(real_db.read_bytes())
    with sqlite3.connect(path) as db:
        db.execute(
            "INSERT INTO experiments (name, artifact_location, lifecycle_stage, creation_time, "
            "last_update_time) VALUES ('e', 'x', 'deleted', 0, 0)"
        )
        (exp_id,) = db.execute("SELECT experiment_id FROM experiments WHERE name = 'e'").fetchone()
    with pytest.raises(ValueError, match=f"--experiment-id {exp_id}"):
        check_tracking(tracking(f"sqlite:///{path}"))
