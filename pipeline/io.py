"""Atomic artefact writing: a killed stage never leaves a half-written file behind."""

import csv
import io
import json
import os
import tempfile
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


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it over ``path``.

    The file ends with the umask's mode, like any file the user creates (``mkstemp`` alone
    would leave it 0600: unreadable to other users, or to a host on a bind mount).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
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


def load_npz(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read an ``.npz`` written by :func:`save_npz`: ``(meta, arrays)``.

    Raises:
        FileNotFoundError: naming the missing artefact.

    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"artefact {path} not found: run the stage that writes it first")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files if k != "meta"}
        meta = json.loads(str(data["meta"]))
    return meta, arrays


def save_figure(path: str | Path, fig: Any) -> None:
    """Save a matplotlib figure as PNG, atomically, and close it."""
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
