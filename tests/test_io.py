"""Artefacts are written atomically with the umask's mode, and read with one-line errors.

A stage's output directory is staged beside it and swapped in whole; what a killed writer
leaves is recognised by its host and pid and removed by the next writer.
"""

import json
import os
import shutil
import stat
import subprocess
import sys

import numpy as np
import pytest

import pipeline.core.staging
from pipeline.core.io import atomic_path, load_json, load_npz, save_json, save_npz
from pipeline.core.staging import (
    STAGE_MADE,
    STAGE_RECORD,
    checkpoint_dir,
    make_stage_dir,
    remove_checkpoint,
    remove_stale,
    staging,
    staging_dir,
    swap_in,
)
from pipeline.core.writers import process_tag


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_artefacts_get_the_mode_of_the_umask(tmp_path, umask):
    old = os.umask(umask)
    try:
        save_json(tmp_path / "m.json", {"a": 1})
        save_npz(tmp_path / "q.npz", {"seed": 0}, q=np.zeros(3))
        plain = tmp_path / "plain.txt"
        plain.write_text("x")  # what the user's own tools would create
    finally:
        os.umask(old)
    want = stat.S_IMODE(plain.stat().st_mode)
    assert want == 0o666 & ~umask
    for name in ("m.json", "q.npz"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == want, name
    assert load_npz(tmp_path / "q.npz")[0] == {"seed": 0}


def test_a_failed_write_leaves_neither_the_file_nor_a_temp_file(tmp_path):
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "out.json") as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed")
    assert list(tmp_path.iterdir()) == []


def damaged(tmp_path, name, how):
    """An artefact under ``artifacts/<stage>/run`` written whole, then damaged ``how``."""
    path = tmp_path / "artifacts" / "train" / "run" / name
    path.parent.mkdir(parents=True)
    if name.endswith(".npz"):
        save_npz(path, {"seed": 0}, q=np.arange(1000.0))
    else:
        save_json(path, {"eval/success_rate": 1.0})
    whole = path.read_bytes()
    noise = np.random.default_rng(0).bytes(len(whole))  # the same bytes every run
    path.write_bytes(whole[: len(whole) // 2] if how == "truncated" else noise)
    return path


@pytest.mark.parametrize("how", ["truncated", "random bytes"])
@pytest.mark.parametrize(
    ("name", "load", "stage"),
    [
        ("q_table.npz", load_npz, "train"),
        ("skill_rf.npz", load_npz, "extract"),
        ("metrics.json", load_json, "train"),  # by its directory artifacts/train/...
    ],
)
def test_a_damaged_artefact_is_one_line_naming_it_and_its_stage(tmp_path, name, load, stage, how):
    path = damaged(tmp_path, name, how)
    with pytest.raises(ValueError) as refused:
        load(path)
    message = str(refused.value)
    assert message.startswith(f"artefact {path} is corrupt or truncated")
    assert message.endswith(f"rerun the {stage} stage") and "\n" not in message
    assert "allow_pickle" not in message  # not numpy's advice to load it unsafely


def test_a_missing_artefact_names_the_stage_that_writes_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="q_skill.npz not found: run the retrain stage"):
        load_npz(tmp_path / "q_skill.npz")


def dead_pid() -> int:
    """The pid of a process that has ended."""
    proc = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True
    )
    return int(proc.stdout)


def stage_output(path, files):
    path.mkdir(parents=True)
    for name, text in files.items():
        (path / name).write_text(text)
    (path / STAGE_RECORD).write_text("{}")


def test_a_temporary_file_carries_the_writers_host_and_pid(tmp_path):
    with atomic_path(tmp_path / "q.npz") as tmp:
        assert f".q.npz.{process_tag()}." in tmp.name and tmp.suffix == ".npz"
    assert staging_dir(tmp_path / "run") == tmp_path / f"run.{process_tag()}"


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two-renames"])
def test_swap_in_replaces_the_whole_directory(tmp_path, monkeypatch, exchange):
    if not exchange:
        monkeypatch.setattr(pipeline.core.staging, "_exchange", lambda a, b: False)
    out = tmp_path / "run"
    stage_output(out, {"metrics.json": "old", "figure.png": "old"})
    with staging(out) as tmp:
        (tmp / "metrics.json").write_text("new")
        assert (out / "metrics.json").read_text() == "old"  # untouched while the stage runs
        swap_in(tmp, out, {"stage": "train"})
    assert sorted(p.name for p in out.iterdir()) == [STAGE_RECORD, "metrics.json"]
    assert (out / "metrics.json").read_text() == "new"
    assert json.loads((out / STAGE_RECORD).read_text()) == {"stage": "train"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # nothing left beside it


def test_a_stage_that_fails_leaves_out_dir_as_it_was_and_nothing_beside_it(tmp_path):
    out = tmp_path / "run"
    stage_output(out, {"metrics.json": "old"})
    with pytest.raises(RuntimeError), staging(out) as tmp:
        (tmp / "metrics.json").write_text("half")
        raise RuntimeError("failed")
    assert (out / "metrics.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_only_a_stage_output_or_an_empty_directory_is_replaced(tmp_path):
    (tmp_path / "empty").mkdir()
    with staging(tmp_path / "empty"):
        pass
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "thesis.tex").write_text("years of work")
    with (
        pytest.raises(ValueError, match="holds files that no stage wrote"),
        staging(tmp_path / "data"),
    ):
        pass
    assert (tmp_path / "data" / "thesis.tex").is_file()
    for out in (".", "..", "/"):
        with pytest.raises(ValueError, match="must name a directory of its own"):
            staging_dir(out)


def test_what_a_killed_writer_left_is_removed_and_a_living_ones_kept(tmp_path):
    out = tmp_path / "run"
    stage_output(out, {"metrics.json": "complete"})
    dead, host = dead_pid(), process_tag().split("-")[1]
    left = [
        tmp_path / f"run.tmp-{host}-{dead}",  # a staging directory of a killed stage
        tmp_path / f".q.npz.tmp-{host}-{dead}.x1_y.npz",  # a killed atomic write
    ]
    kept = [
        tmp_path / f"run.tmp-{host}-{os.getpid()}",  # this process: still running
        tmp_path / f"run.tmp-otherhost-{dead}",  # another host: cannot tell
        tmp_path / "run.checkpoint",  # not a temporary name
    ]
    left[0].mkdir()
    (left[0] / STAGE_MADE).write_text("{}")  # as a stage makes it
    (left[0] / "q_table.npz").write_text("half")
    left[1].write_text("half")
    for path in kept:
        path.mkdir()
    assert sorted(remove_stale(tmp_path)) == sorted(left)
    assert all(not p.exists() for p in left) and all(p.exists() for p in kept)
    assert (out / "metrics.json").read_text() == "complete"


def test_a_directory_moved_aside_by_an_interrupted_swap_is_put_back(tmp_path):
    host = process_tag().split("-")[1]
    aside = tmp_path / f"run.old-{host}-{dead_pid()}"
    stage_output(aside, {"metrics.json": "complete"})
    remove_stale(tmp_path, "run.")
    assert (tmp_path / "run" / "metrics.json").read_text() == "complete"
    assert not aside.exists()


def test_what_no_stage_made_beside_out_dir_is_refused_and_kept(tmp_path):
    """A checkpoint directory, or a staging name of a dead process, without a stage's mark."""
    out = tmp_path / "run"
    host, dead = process_tag().split("-")[1], dead_pid()
    for mine, files in [
        (tmp_path / "run.checkpoint", {"n.txt": "keep"}),
        (tmp_path / "run.checkpoint", {STAGE_RECORD: "{}"}),  # another run's out_dir
        (tmp_path / f"run.tmp-{host}-{dead}", {"n.txt": "keep"}),
    ]:
        mine.mkdir()
        for name, text in files.items():
            (mine / name).write_text(text)
        with pytest.raises(ValueError) as refused, staging(out):
            pass
        assert str(refused.value) == (
            f"{mine} holds files that no stage wrote: remove it or choose another out_dir"
        )
        assert {p.name: p.read_text() for p in mine.iterdir()} == files and not out.exists()
        assert sorted(p.name for p in tmp_path.iterdir()) == [mine.name]
        shutil.rmtree(mine)


def test_a_stage_made_directory_carries_its_mark_until_it_is_out_dir(tmp_path):
    out = tmp_path / "run"
    with staging(out) as tmp:
        assert (tmp / STAGE_MADE).is_file()  # from the moment it exists
        make_stage_dir(checkpoint_dir(out))  # as an agent makes its checkpoint directory
        (checkpoint_dir(out) / "checkpoint.pt").write_text("state")
        swap_in(tmp, out, {"stage": "train"})
    assert sorted(p.name for p in out.iterdir()) == [STAGE_RECORD]  # the mark is not output
    with staging(out):  # a killed run's checkpoint directory is the stage's own
        pass
    remove_checkpoint(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.parametrize(
    ("out", "inputs", "how"),
    [
        ("a/t", {"train_dir": "a/t"}, "is"),
        ("a/t", {"train_dir": "a/./x/../t/"}, "is"),
        ("a", {"extract_dir": "a/t"}, "contains"),
        ("a/t/new", {"retrain_dirs.paper": "a/t"}, "lies inside"),
        ("a/link/new", {"reference_train_dir": "a/t"}, "lies inside"),  # through a symlink
    ],
)
def test_an_out_dir_on_one_of_the_stages_inputs_is_refused(tmp_path, monkeypatch, out, inputs, how):
    monkeypatch.chdir(tmp_path)  # the paths as a command line gives them
    stage_output(tmp_path / "a", {})
    stage_output(tmp_path / "a" / "t", {"q_table.npz": "input"})
    (tmp_path / "a" / "link").symlink_to(tmp_path / "a" / "t")
    before = sorted(tmp_path.rglob("*"))
    ((key, path),) = inputs.items()
    with pytest.raises(ValueError) as refused, staging(out, inputs):
        pass
    assert str(refused.value) == (
        f"out_dir {out} {how} {key} {path}, an input of the stage: choose an "
        "out_dir apart from the stage's inputs"
    )
    assert sorted(tmp_path.rglob("*")) == before
    with staging(tmp_path / "b", {"train_dir": tmp_path / "a" / "t"}):  # beside it: fine
        pass


def test_out_dir_is_locked_while_a_stage_writes_it(tmp_path):
    out, lock = tmp_path / "run", tmp_path / "run.stage-lock"
    host = process_tag().split("-")[1]
    with staging(out):
        assert json.loads(lock.read_text()) == {"host": host, "pid": os.getpid()}
        with pytest.raises(ValueError) as refused, staging(out):
            pass
        assert str(refused.value) == (
            f"out_dir {out} is being written by process {os.getpid()} on {host} ({lock}): "
            f"wait for it to end, or remove {lock} if it has"
        )
        assert lock.is_file()  # still the first writer's
    assert not lock.exists()
    lock.write_text(json.dumps({"host": host, "pid": dead_pid()}))  # a killed writer's
    with staging(out):
        assert json.loads(lock.read_text())["pid"] == os.getpid()
    lock.write_text(json.dumps({"host": "otherhost", "pid": dead_pid()}))  # cannot tell
    with (
        pytest.raises(ValueError, match="is being written by process .* on otherhost"),
        staging(out),
    ):
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == [lock.name]
