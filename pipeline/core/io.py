"""Artefacts: written atomically, read with errors that name the file and its stage.

A killed stage never leaves a half-written file behind; a missing, corrupt or truncated
artefact is one line naming it and the stage that writes it.

Files are written to a temporary file beside them and renamed (:func:`atomic_path`); a
stage's whole output directory is written into a staging directory beside it and swapped
in at once (:func:`staging`, :func:`swap_in`). Every temporary name carries the writer's
host and pid (:func:`process_tag`), so a later writer removes what a killed one left behind
(:func:`remove_stale`) without touching the temporary files of a process still running.
"""

import contextlib
import csv
import ctypes
import errno
import io
import json
import os
import re
import shutil
import socket
import tempfile
import zipfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np


def umask_mode() -> int:
    """The mode a newly created file gets under the process's umask (``0o666 & ~umask``)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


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
    save_json(tmp / STAGE_RECORD, record)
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


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it over ``path``.

    The file ends with the umask's mode, like any file the user creates (``mkstemp`` alone
    would leave it 0600: unreadable to other users, or to a host on a bind mount).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    prefix = f".{path.name}.{process_tag()}."
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=prefix, suffix=path.suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, umask_mode())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _write_text(path: str | Path, write: Any) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        write(f)


def save_text(path: str | Path, text: str) -> None:
    """Write ``text``, atomically."""
    _write_text(path, lambda f: f.write(text))


def save_json(path: str | Path, data: Any) -> None:
    """Write ``data`` as indented JSON, atomically."""
    _write_text(path, lambda f: json.dump(data, f, indent=2, sort_keys=True))


def save_csv(path: str | Path, rows: Sequence[dict[str, Any]]) -> None:
    """Write a list of dicts (same keys) as CSV with a header, atomically."""

    def write(f: IO[str]) -> None:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else [])
        writer.writeheader()
        writer.writerows(rows)

    _write_text(path, write)


def save_npz(path: str | Path, meta: dict[str, Any], **arrays: np.ndarray) -> None:
    """Write arrays plus a JSON ``meta`` record into one ``.npz``, atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, meta=np.array(json.dumps(meta, sort_keys=True)), **arrays)
    with atomic_path(path) as tmp:
        tmp.write_bytes(buf.getvalue())


#: Which stage writes an artefact, by file name (others: by ``artifacts/<stage>/...``).
MAKERS = {
    "q_table.npz": "train",
    "checkpoint.pt": "train",
    "skill_rf.npz": "extract",
    "experience.npz": "extract",
    "q_skill.npz": "retrain",
    "h2.npz": "verify",
    "verify.json": "verify",
    "transfer.json": "transfer",
}
STAGES = ("train", "extract", "retrain", "verify", "transfer", "report")
#: What reading a damaged artefact raises (zip, pickle, JSON and torch's own errors).
CORRUPT = (zipfile.BadZipFile, EOFError, OSError, KeyError, ValueError, RuntimeError)


def maker(path: str | Path) -> str:
    """The stage that writes ``path`` ("the train stage"), as far as its name tells."""
    path = Path(path)
    stage = MAKERS.get(path.name) or next(
        (part for part in reversed(path.parent.parts) if part in STAGES), None
    )
    return f"the {stage} stage" if stage else "the stage that writes it"


def corrupt(path: str | Path, error: BaseException | str) -> ValueError:
    """The one-line error for an unreadable artefact (raise it ``from None``)."""
    if isinstance(error, BaseException):
        text = str(error).splitlines()[0][:120] if str(error) else ""
        error = f"{type(error).__name__}: {text}" if text else type(error).__name__
    return ValueError(
        f"artefact {path} is corrupt or truncated ({error}): delete it and rerun {maker(path)}"
    )


def require_file(path: str | Path) -> Path:
    """``path`` if it is a file; else FileNotFoundError naming it and its stage."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"artefact {path} not found: run {maker(path)} first")
    return path


def load_npz(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read an ``.npz`` written by :func:`save_npz`: ``(meta, arrays)``.

    Raises:
        FileNotFoundError: naming the missing artefact.
        ValueError: naming a corrupt or truncated one (or one that is not an ``.npz``).

    """
    path = require_file(path)
    if not zipfile.is_zipfile(path):  # np.load would try it as a pickle
        raise corrupt(path, "not an .npz archive")
    try:
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files if k != "meta"}
            meta = json.loads(str(data["meta"]))
    except CORRUPT as e:
        raise corrupt(path, e) from None
    return meta, arrays


def load_json(path: str | Path) -> Any:
    """Read a JSON artefact (e.g. ``metrics.json``), naming a missing or corrupt one."""
    path = require_file(path)
    try:
        return json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError) as e:
        raise corrupt(path, e) from None


def save_figure(path: str | Path, fig: Any) -> None:
    """Save a matplotlib figure as PNG, atomically, and close it."""
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
