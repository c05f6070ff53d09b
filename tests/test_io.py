"""Artefacts are written atomically with the umask's mode, and read with one-line errors."""

import os
import stat

import numpy as np
import pytest

from pipeline.io import atomic_path, load_json, load_npz, save_json, save_npz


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
    path.write_bytes(whole[: len(whole) // 2] if how == "truncated" else os.urandom(len(whole)))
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
