"""A stage's output directory: staged beside it, swapped in whole, leftovers cleared.

A stage writes its whole ``out_dir`` into a staging directory beside it (:func:`staging`)
that is swapped in at once when it has finished (:func:`swap_in`), so ``out_dir`` is always
the complete previous result or the complete new one. Every temporary name carries the
writer's host and pid (:func:`~pipeline.core.writers.process_tag`), so a later writer
removes what a killed one left behind (:func:`remove_stale`) without touching the temporary
files of a process still running. An agent's resumable state lives beside ``out_dir`` too
(:func:`checkpoint_dir`). While a stage writes ``out_dir``, a lock file beside it keeps a
second one out (:func:`~pipeline.core.writers.locked`).

A stage deletes or replaces only what a stage wrote: an ``out_dir`` with :data:`STAGE_RECORD`,
and the directories it makes beside it (staging, checkpoint), which carry :data:`STAGE_MADE`
from the moment they exist (:func:`make_stage_dir`). Anything else there is refused
(:func:`check_stage_made`), never deleted.
"""

import contextlib
import ctypes
import errno
import json
import os
import re
import shutil
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from pipeline.core.writers import _host, locked, process_ended, process_tag

#: A temporary name's tag: ``<kind>-<host>-<pid>`` (``tmp``: being written; ``old``: the
#: previous directory, moved aside while a new one is swapped in).
_TAG = re.compile(r"\.(?P<kind>tmp|old)-(?P<host>\w+)-(?P<pid>\d+)(?=\.|$)")
#: Written last into a staged directory: a stage's finished output, which a stage may replace.
STAGE_RECORD = ".stage.json"
#: Written into a directory a stage makes beside ``out_dir`` (its staging directory, its
#: checkpoint directory) as soon as it is made: a stage made it, so a stage may delete it.
#: Not part of ``out_dir``: :func:`swap_in` removes it from the staging directory.
STAGE_MADE = ".stage-made"
#: A killed atomic write (:func:`pipeline.core.io.atomic_path`): ``.<name>.<tag>.<random>``.
_ATOMIC_TEMP = re.compile(r"^\..+\.tmp-\w+-\d+\.")


def made_by_stage(path: str | Path, *, output: bool = False) -> bool:
    """Whether a stage made ``path``, so that a stage may delete it.

    A directory that carries :data:`STAGE_MADE` (with ``output``, or :data:`STAGE_RECORD`:
    a stage's finished output, as a previous ``out_dir`` moved aside by :func:`swap_in` is),
    or is empty (nothing in it to lose: a stage's directory in the instant before it is
    marked); or a file named as a killed atomic write.
    """
    path = Path(path)
    if path.is_symlink() or not path.is_dir():
        return path.is_file() and _ATOMIC_TEMP.match(path.name) is not None
    marks = (path / STAGE_MADE, path / STAGE_RECORD) if output else (path / STAGE_MADE,)
    return any(m.is_file() for m in marks) or not any(path.iterdir())


def check_stage_made(path: str | Path, *, output: bool = False) -> None:
    """Refuse a ``path`` that exists and that no stage made (:func:`made_by_stage`).

    Raises:
        ValueError: naming ``path`` and the fix.

    """
    if os.path.lexists(path) and not made_by_stage(path, output=output):
        raise ValueError(
            f"{path} holds files that no stage wrote: remove it or choose another out_dir"
        )


def make_stage_dir(path: str | Path) -> Path:
    """Make the directory ``path`` (and its parents) as a stage's: it carries :data:`STAGE_MADE`.

    An existing directory is taken only if a stage made it (:func:`check_stage_made`); it is
    empty until marked, so no moment leaves a directory that holds something and no mark.
    """
    path = Path(path)
    check_stage_made(path)
    mark = path / STAGE_MADE
    try:
        path.mkdir(parents=True, exist_ok=True)
        if not mark.is_file():
            mark.write_text(json.dumps({"host": _host(), "pid": os.getpid()}) + "\n")
    except OSError as e:
        raise ValueError(f"cannot make {path}: {e.strerror}: choose another out_dir") from None
    return path


def remove_stale(directory: str | Path, prefix: str = "") -> list[Path]:
    """Remove the temporary files and directories that ended processes left in ``directory``.

    Only names starting with ``prefix`` that carry the tag of a process of this host that is
    no longer running count. A directory moved aside by an interrupted :func:`swap_in`
    (``<name>.old-...``) is put back if ``<name>`` is missing, else removed.

    Returns:
        The paths removed or restored.

    Raises:
        ValueError: if one of them is not a stage's (:func:`check_stage_made`); then
            nothing is removed.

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
        found.append((entry, tag))
    for entry, _ in found:  # all of them first: a refusal leaves everything in place
        check_stage_made(entry, output=True)
    for entry, tag in found:
        original = entry.with_name(entry.name[: tag.start()])
        if tag["kind"] == "old" and not original.exists():
            os.rename(entry, original)
        elif entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)
    return [entry for entry, _ in found]


def checkpoint_dir(out_dir: str | Path) -> Path:
    """Where an agent keeps the resumable state of a run into ``out_dir``: ``<out_dir>.checkpoint``.

    Beside ``out_dir``, not in it: it survives a killed run (``resume=true`` reads it) and is
    removed once the run's ``out_dir`` is swapped in (:func:`remove_checkpoint`). The agent
    makes it with :func:`make_stage_dir`.
    """
    out = _own_name(out_dir)
    return out.with_name(f"{out.name}.checkpoint")


def remove_checkpoint(out_dir: str | Path) -> None:
    """Remove ``out_dir``'s :func:`checkpoint_dir` (``out_dir`` is complete) if a stage made it."""
    path = checkpoint_dir(out_dir)
    if path.is_dir() and made_by_stage(path):
        shutil.rmtree(path, ignore_errors=True)


def _own_name(out: str | Path) -> Path:
    """``out`` as a path; ValueError if it names no directory of its own (``.``, ``..``, ``/``)."""
    if Path(out).name in ("", ".", ".."):
        raise ValueError(
            f"out_dir {str(out)!r} must name a directory of its own: give out_dir a path such "
            "as runs/mine"
        )
    return Path(out)


def staging_dir(out: str | Path) -> Path:
    """Where this process stages ``out``: the sibling ``<out>.tmp-<host>-<pid>``.

    Raises:
        ValueError: if ``out`` names no directory of its own (``.``, ``..``, ``/``).

    """
    out = _own_name(out)
    return out.with_name(f"{out.name}.{process_tag()}")


def check_writable(out: str | Path) -> None:
    """Refuse an ``out`` beside which this process cannot write (staging, swapping it in).

    The directory checked is ``out``'s parent, or its nearest ancestor that exists (the
    others are made).

    Raises:
        ValueError: naming that directory and the fix.

    """
    parent = Path(os.path.abspath(out)).parent
    while not os.path.lexists(parent) and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"out_dir {out}: {parent} is not a directory: choose another out_dir")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(
            f"out_dir {out}: {parent} is not writable: choose another out_dir or make it writable"
        )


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


def check_apart(out: str | Path, inputs: Mapping[str, str | Path]) -> None:
    """Refuse an ``out`` that is, contains or lies inside one of the stage's input directories.

    ``inputs`` maps each input's config key to its path. Both sides are compared as real
    paths (symlinks and ``..`` resolved): replacing ``out`` would destroy such an input.

    Raises:
        ValueError: naming ``out``, the input and the fix.

    """
    here = Path(os.path.realpath(out))
    for key, path in inputs.items():
        there = Path(os.path.realpath(path))
        if here == there:
            how = "is"
        elif here.is_relative_to(there):
            how = "lies inside"
        elif there.is_relative_to(here):
            how = "contains"
        else:
            continue
        raise ValueError(
            f"out_dir {out} {how} {key} {path}, an input of the stage: choose an out_dir "
            "apart from the stage's inputs"
        )


@contextmanager
def staging(out: str | Path, inputs: Mapping[str, str | Path] | None = None) -> Iterator[Path]:
    """A fresh directory to write ``out``'s new contents into; removed on exit if not swapped in.

    First refuses an ``out`` beside which it cannot write (:func:`check_writable`), one on
    one of the stage's ``inputs`` (config key -> directory: :func:`check_apart`) and one that
    another stage is writing (:func:`locked`: held until the block ends); then a
    :func:`checkpoint_dir` that no stage made and an ``out`` that may not be replaced
    (:func:`check_replaceable`), and removes what killed writers of ``out`` left beside it
    and in its checkpoint directory (:func:`remove_stale`; refused if a stage did not write
    it). The directory may exist already (Hydra's run directory, made by
    :func:`make_stage_dir`: its ``.hydra/`` record and log are kept).
    """
    out = Path(out)
    tmp = staging_dir(out)
    check_writable(out)
    check_apart(out, inputs or {})
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ValueError(
            f"cannot make {out.parent}: {e.strerror}: choose another out_dir"
        ) from None
    with locked(out):
        check_stage_made(checkpoint_dir(out))
        remove_stale(out.parent, f"{out.name}.")
        check_replaceable(out)
        remove_stale(checkpoint_dir(out))
        make_stage_dir(tmp)
        try:
            yield tmp
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)


def swap_in(tmp: str | Path, out: str | Path, record: dict[str, Any]) -> None:
    """Make the complete directory ``tmp`` the new ``out``; the previous ``out`` is deleted.

    ``record`` is saved as :data:`STAGE_RECORD` in ``tmp`` first, then its
    :data:`STAGE_MADE` is removed (``out`` holds only what the stage wrote). Where the kernel can
    (Linux ``renameat2(RENAME_EXCHANGE)``) the two directories trade places atomically, so
    ``out`` is at every moment the complete old or the complete new result. Elsewhere the old
    one is renamed aside first; a kill between the two renames leaves it as
    ``<out>.old-<host>-<pid>``, which :func:`remove_stale` puts back.
    """
    tmp, out = Path(tmp), Path(out)
    # as save_json writes it; the staging directory is not visible yet, so no temp file
    (tmp / STAGE_RECORD).write_text(json.dumps(record, indent=2, sort_keys=True))
    (tmp / STAGE_MADE).unlink(missing_ok=True)  # after the record: never without a mark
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
