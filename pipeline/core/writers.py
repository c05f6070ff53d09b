"""Who writes: this process's tag on temporary names, whether a writer has ended, the lock.

Every temporary name carries its writer's host and pid (:func:`process_tag`), so a later
writer can tell what a killed one left (:func:`process_ended`: only this host can tell). While
a stage writes ``out_dir``, a lock file beside it keeps a second writer out (:func:`locked`).
"""

import contextlib
import fcntl
import json
import os
import re
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

#: Beside ``out_dir`` while a stage writes it (:func:`locked`): ``<out_dir>.stage-lock``.
LOCK_SUFFIX = ".stage-lock"


def _host() -> str:
    return re.sub(r"\W", "_", socket.gethostname()) or "host"


def process_tag(kind: str = "tmp") -> str:
    """``<kind>-<host>-<pid>``: this process's mark on a temporary file or directory."""
    return f"{kind}-{_host()}-{os.getpid()}"


def process_ended(host: str, pid: int) -> bool:
    """Whether process ``pid`` of ``host`` is known to have ended (only this host can tell)."""
    if re.sub(r"\W", "_", host) != _host():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # alive, another user's
        return False
    return False


def lock_path(out: str | Path) -> Path:
    """The lock file of ``out``: ``<out>.stage-lock``, beside it."""
    out = Path(out)
    return out.with_name(f"{out.name}{LOCK_SUFFIX}")


def _holder(lock: Path) -> tuple[str, int] | None:
    """The host and pid written in ``lock``; None if it is gone or unreadable."""
    try:
        held = json.loads(lock.read_text())
        return str(held["host"]), int(held["pid"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


@contextmanager
def _parent_locked(directory: Path) -> Iterator[None]:
    """While the block runs, no other process of this host takes a lock in ``directory``."""
    fd = os.open(directory, os.O_RDONLY)
    try:
        with contextlib.suppress(OSError):  # a file system without flock: O_EXCL alone
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _take(out: Path, lock: Path) -> None:
    """Create ``lock`` holding this process's host and pid; refuse while another holds it."""
    mine = {"host": _host(), "pid": os.getpid()}
    with _parent_locked(lock.parent):
        for _ in range(2):
            try:
                fd = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            except FileExistsError:
                holder = _holder(lock)
                if holder is not None and process_ended(*holder):
                    lock.unlink(missing_ok=True)  # a killed writer's: cleared
                    continue
                if holder is None:
                    raise ValueError(
                        f"out_dir {out} is locked by {lock}, which names no process: remove it "
                        "if no stage is writing out_dir"
                    ) from None
                raise ValueError(
                    f"out_dir {out} is being written by process {holder[1]} on {holder[0]} "
                    f"({lock}): wait for it to end, or remove {lock} if it has"
                ) from None
            with os.fdopen(fd, "w") as f:
                f.write(json.dumps(mine) + "\n")
            return


@contextmanager
def locked(out: str | Path) -> Iterator[Path]:
    """Hold ``out``'s :func:`lock_path` while the block runs: one writer of ``out`` at a time.

    The lock file is created exclusively (``O_CREAT | O_EXCL``) and holds this process's host
    and pid; it is removed when the block ends. A lock of a process of this host that has
    ended (:func:`process_ended`: it was killed) is cleared; any other is refused.

    Raises:
        ValueError: naming the process that holds ``out`` and the fix.

    """
    out = Path(out)
    lock = lock_path(out)
    _take(out, lock)
    try:
        yield lock
    finally:
        if _holder(lock) == (_host(), os.getpid()):
            lock.unlink(missing_ok=True)
