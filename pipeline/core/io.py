"""Artefacts: written atomically, read with errors that name the file and its stage.

A killed stage never leaves a half-written file behind; a missing, corrupt or truncated
artefact is one line naming it and the stage that writes it.

Files are written to a temporary file beside them and renamed (:func:`atomic_path`; its
name carries the writer's host and pid, :func:`~pipeline.core.writers.process_tag`); a
stage's whole output directory is staged and swapped in at once (:mod:`pipeline.core.staging`).
"""

import csv
import io
import json
import os
import tempfile
import zipfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

from pipeline.core.writers import process_tag


def umask_mode() -> int:
    """The mode a newly created file gets under the process's umask (``0o666 & ~umask``)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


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
