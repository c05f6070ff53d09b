"""A stage's output directory: staged beside it, swapped in whole, leftovers cleared.

A stage writes its whole ``out_dir`` into a staging directory beside it (:func:`staging`)
that is swapped in at once when it has finished (:func:`swap_in`), so ``out_dir`` is always
the complete previous result or the complete new one. Every temporary name carries the
writer's host and pid (:func:`process_tag`), so a later writer removes what a killed one
left behind (:func:`remove_stale`) without touching the temporary files of a process still
running. An agent's resumable state lives beside ``out_dir`` too (:func:`checkpoint_dir`).
"""

import contextlib
import ctypes
import errno
import json
import os
import re
import shutil
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

#: A temporary name's tag: ``<kind>-<host>-<pid>`` (``tmp``: being written; ``old``: the
#: previous directory, moved aside while a new one is swapped in).
_TAG = re.compile(r"\.(?P<kind>tmp|old)-(?P<host>\w+)-(?P<pid>\d+)(?=\.|$)")
#: Written last into a staged directory: a stage's finished output, which a stage may replace.
STAGE_RECORD = ".stage.json"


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


def remove_stale(directory: str | Path, prefix: str = "") -> list[Path]:
    """Remove the temporary files and directories that ended processes left in ``directory``.

    Only names starting with ``prefix`` that carry the tag of a process of this host that is
    no longer running count. A directory moved aside by an interrupted :func:`swap_in`
    (``<name>.old-...``) is put back if ``<name>`` is missing, else removed.

    Returns:
        The paths removed or restored.

    """
    directory = Path(directory)
    if not directory.is_dir():
        return []
    found = []
    for entry in sorted(directory.iterdir()):
        tag = _TAG.search(entry.name)
        if not entry.name.startswith(prefix) or tag is None:
            continue
        if not process_ended(tag["host"], int(tag["pid"])):
            continue
        original = entry.with_name(entry.name[: tag.start()])
        if tag["kind"] == "old" and not original.exists():
            os.rename(entry, original)
        elif entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)
        found.append(entry)
    return found


def checkpoint_dir(out_dir: str | Path) -> Path:
    """Where an agent keeps the resumable state of a run into ``out_dir``: ``<out_dir>.checkpoint``.

    Beside ``out_dir``, not in it: it survives a killed run (``resume=true`` reads it) and is
    removed once the run's ``out_dir`` is swapped in.
    """
    out = Path(out_dir)
    return out.with_name(f"{out.name}.checkpoint")


def staging_dir(out: str | Path) -> Path:
    """Where this process stages ``out``: the sibling ``<out>.tmp-<host>-<pid>``.

    Raises:
        ValueError: if ``out`` names no directory of its own (``.``, ``..``, ``/``).

    """
    out = Path(out)
    if out.name in ("", ".", ".."):
        raise ValueError(f"out_dir {str(out)!r} must name a directory of its own")
    return out.with_name(f"{out.name}.{process_tag()}")


def check_replaceable(out: str | Path) -> None:
    """Refuse an ``out`` that a stage may not replace: anything but a stage's output or empty.

    Raises:
        ValueError: naming ``out`` and the fix.

    """
    out = Path(out)
    if not out.exists():
        return
    if not out.is_dir() or out.is_symlink():
        raise ValueError(f"out_dir {out} exists and is not a directory: pick another out_dir")
    if (out / STAGE_RECORD).is_file() or not any(out.iterdir()):
        return
    raise ValueError(
        f"out_dir {out} holds files that no stage wrote (no {STAGE_RECORD}); a stage replaces "
        "its out_dir whole: pick another out_dir, or remove that one"
    )


@contextmanager
def staging(out: str | Path) -> Iterator[Path]:
    """A fresh directory to write ``out``'s new contents into; removed on exit if not swapped in.

    First refuses an ``out`` that may not be replaced (:func:`check_replaceable`) and removes
    what killed writers of ``out`` left beside it (:func:`remove_stale`). The directory may
    exist already (Hydra's run directory: its ``.hydra/`` record and log are kept).
    """
    out = Path(out)
    tmp = staging_dir(out)
    remove_stale(out.parent, f"{out.name}.")
    check_replaceable(out)
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        yield tmp
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def swap_in(tmp: str | Path, out: str | Path, record: dict[str, Any]) -> None:
    """Make the complete directory ``tmp`` the new ``out``; the previous ``out`` is deleted.

    ``record`` is saved as :data:`STAGE_RECORD` in ``tmp`` first. Where the kernel can
    (Linux ``renameat2(RENAME_EXCHANGE)``) the two directories trade places atomically, so
    ``out`` is at every moment the complete old or the complete new result. Elsewhere the old
    one is renamed aside first; a kill between the two renames leaves it as
    ``<out>.old-<host>-<pid>``, which :func:`remove_stale` puts back.
    """
    tmp, out = Path(tmp), Path(out)
    # as save_json writes it; the staging directory is not visible yet, so no temp file
    (tmp / STAGE_RECORD).write_text(json.dumps(record, indent=2, sort_keys=True))
    if _exchange(tmp, out):
        shutil.rmtree(tmp, ignore_errors=True)  # now the previous out
        return
    old = out.with_name(f"{out.name}.{process_tag('old')}")
    with contextlib.suppress(FileNotFoundError):
        os.rename(out, old)
    os.rename(tmp, out)
    shutil.rmtree(old, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Swap the paths ``a`` and ``b`` atomically; False if ``b`` is missing or unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOENT, errno.EINVAL, errno.ENOSYS, errno.EXDEV, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), str(b))
