"""Opening a SQLite store safely when the jobs of a parallel sweep start together."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from pipeline.tracking.settings import _sqlite_path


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
