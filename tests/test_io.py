"""Artefacts are written atomically and get the umask's mode, like any file the user makes."""

import os
import stat

import numpy as np
import pytest

from pipeline.io import atomic_path, load_npz, save_json, save_npz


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
