"""The tracker process: a job's MLflow run, logged from a child process beside the job.

Importing MLflow and opening its store take about 3 s; a job that did both itself would
wait for them before its own work. :func:`tracked_run` instead starts
``python -m pipeline.tracking`` first thing and sends it the run's calls through a
pipe; the job goes on at once, and its work overlaps MLflow's start-up on another core. Only
:attr:`Tracker.run_id` and :meth:`Tracker.end` wait for the child.

The protocol, both ends in this module: every message is a pickled tuple behind its 8-byte
length. The parent sends ``("start", kwargs of Session)``, then ``(method, args)`` of
:class:`~pipeline.tracking.session.Session`, then ``("end", (status, error))``; the child
answers ``("run", run id)`` or ``("failed", problem)`` after the start, and
``("ended", problem, warning)`` after the end. The child's first failed call is the
``problem``: it makes no further calls and ends the run FAILED. A parent that goes away
without ``end`` (killed) ends the run KILLED.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import struct
import subprocess
import sys
from pathlib import Path
from typing import IO, Any

#: The ``error`` tag of a run whose job went away without ending it (SIGKILL, a crash).
ORPHANED = "its process ended without ending the run (killed by SIGKILL?); ended by its tracker"
#: Seconds a job interrupted while its run ends (a second signal) still gives the tracker.
END_WAIT_S = 10.0
_LENGTH = struct.Struct("<Q")
_ROOT = str(Path(__file__).resolve().parents[2])  # the child imports this very code


class TrackingError(ValueError):
    """The tracker process died, or MLflow refused a call: one line, the run incomplete."""


def _write(stream: IO[bytes], message: tuple) -> None:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_LENGTH.pack(len(data)) + data)
    stream.flush()


def _read(stream: IO[bytes]) -> tuple | None:
    """The next message, or None at the end of the stream."""
    head = stream.read(_LENGTH.size)
    if len(head) < _LENGTH.size:
        return None
    data = stream.read(_LENGTH.unpack(head)[0])
    return pickle.loads(data)


def _one_line(e: BaseException) -> str:
    return " ".join(f"{type(e).__name__}: {e}".split())


def _spawn() -> subprocess.Popen:
    path = os.environ.get("PYTHONPATH")
    env = {**os.environ, "PYTHONPATH": _ROOT if not path else f"{_ROOT}{os.pathsep}{path}"}
    return subprocess.Popen(
        [sys.executable, "-m", "pipeline.tracking"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        env=env,
        process_group=0,  # Ctrl-C reaches the job, which ends the run KILLED
    )


_spare: subprocess.Popen | None = None


def prestart() -> None:
    """Start a tracker process now, for this process's next :class:`Tracker` to take.

    A stage calls it first thing, so that MLflow is imported while the stage composes its
    config and imports its own modules, before it knows where to log. A process that ends
    without taking it ends it at once: the tracker sees its stdin close before any start.
    """
    global _spare
    if _spare is None:
        _spare = _spawn()


class Tracker:
    """The parent's end: sends calls without waiting; waits only for the run id and the end."""

    def __init__(self, start: dict[str, Any]) -> None:
        """Start the child (or take the :func:`prestart` one) and send it ``start``.

        ``start``: the arguments of its ``Session``.
        """
        global _spare
        spare, _spare = _spare, None
        self._proc = spare if spare is not None and spare.poll() is None else _spawn()
        self._run_id: str | None = None
        self._problem: str | None = None
        self.call("start", start)

    def call(self, method: str, *args: Any) -> None:
        """Queue ``Session.method(*args)``; a dead child is reported by :meth:`end`."""
        with contextlib.suppress(OSError):  # BrokenPipeError: the child died
            _write(self._proc.stdin, (method, args))

    def _reply(self) -> tuple:
        found = _read(self._proc.stdout)
        if found is not None:
            return found
        code = self._proc.wait()
        return ("failed", f"the tracker process ended unexpectedly (exit status {code})")

    @property
    def known_run_id(self) -> str | None:
        """The run's id if the child has told it (no waiting)."""
        return self._run_id

    @property
    def run_id(self) -> str:
        """The run's id, once the child has created it.

        Raises:
            TrackingError: the child could not start the run.

        """
        if self._run_id is None and self._problem is None:
            kind, value = self._reply()[:2]
            if kind == "run":
                self._run_id = value
            else:
                self._problem = value
        if self._problem is not None and self._run_id is None:
            raise TrackingError(f"tracking: {self._problem}")
        return self._run_id  # type: ignore[return-value]

    def end(self, status: str, error: str | None) -> tuple[str | None, str | None]:
        """End the run; wait for every queued call. Returns ``(problem, warning)``."""
        self.call("end", status, error)
        with contextlib.suppress(OSError):
            self._proc.stdin.close()
        try:
            with contextlib.suppress(TrackingError):
                self.run_id  # noqa: B018  (reads the start's answer)
            reply = self._reply()
        except BaseException:  # e.g. SIGTERM meanwhile: let the run end first, briefly
            with contextlib.suppress(BaseException):
                self._proc.wait(timeout=END_WAIT_S)
            raise
        self._proc.wait()
        self._proc.stdout.close()
        return (reply[1], reply[2]) if reply[0] == "ended" else (reply[1], None)


def _import_mlflow() -> None:
    """MLflow's client and the SQLite store's module: most of the tracker's start-up."""
    with contextlib.suppress(Exception):  # the Session's own imports then say what is wrong
        import mlflow.entities  # noqa: F401
        import mlflow.store.tracking.sqlalchemy_store  # noqa: F401
        import mlflow.tracking  # noqa: F401


def main() -> None:
    """The child: start the run, make the calls in order, end it, answer, exit."""
    replies = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # anything MLflow prints goes to stderr, not into the replies
    requests = sys.stdin.buffer
    import logging
    import threading

    logging.basicConfig(level=logging.WARNING, format="[%(asctime)s][%(name)s] %(message)s")
    imports = threading.Thread(target=_import_mlflow, daemon=True)
    imports.start()  # meanwhile, wait for the start: none (a spare not taken) exits at once
    first = _read(requests)
    if first is None:
        os._exit(0)
    imports.join()
    from pipeline.tracking.session import Session

    def answer(*message: Any) -> None:
        with contextlib.suppress(OSError):  # the parent went away
            _write(replies, message)

    session = problem = warning = None
    try:
        _, (start,) = first
        session = Session(**start)
        answer("run", session.run_id)
    except Exception as e:
        problem = _one_line(e)
        answer("failed", problem)
    status, error = "KILLED", ORPHANED
    while True:
        try:
            message = _read(requests)
        except Exception as e:  # a message that does not unpickle
            problem = problem or _one_line(e)
            continue
        if message is None:
            break
        method, args = message
        if method == "end":
            status, error = args
            break
        if problem is None:
            try:
                getattr(session, method)(*args)
            except Exception as e:
                problem = _one_line(e)
    if session is not None:
        if problem is not None and status == "FINISHED":
            status, error = "FAILED", f"tracking: {problem}"
        try:
            session.end(status, error)
        except Exception as e:
            warning = _one_line(e)
    answer("ended", problem, warning)
    sys.stderr.flush()
    os._exit(0)  # nothing left to flush; tearing down MLflow (and torch) took 2.5 s, measured
