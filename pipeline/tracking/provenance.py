"""Where a run comes from: the git commit, the Hydra multirun job, and the tags of every run."""

from __future__ import annotations

import contextlib
import getpass
import os
import socket
import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pipeline.tracking.params import MAX_TAG_VAL_LENGTH, _cut

#: The repository whose ``git rev-parse HEAD`` tags every run.
REPO_DIR = Path(__file__).resolve().parents[2]


def git_commit(repo: Path = REPO_DIR) -> tuple[str | None, bool | None]:
    """``(HEAD commit, working tree has uncommitted changes)`` of ``repo``; Nones if unknown."""

    def git(*args: str) -> str:
        return subprocess.run(
            ["git", *args], cwd=repo, capture_output=True, text=True, timeout=5, check=True
        ).stdout.strip()

    try:
        commit = git("rev-parse", "HEAD")
    except (OSError, subprocess.SubprocessError):
        return None, None
    try:
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        dirty = None
    return commit, dirty


def hydra_job() -> dict[str, str]:
    """``sweep_id`` (the resolved ``hydra.sweep.dir``) and ``hydra_job_num`` of a multirun job.

    Empty outside Hydra and for single runs.
    """
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode
    except ImportError:
        return {}
    if not HydraConfig.initialized():
        return {}
    hc = HydraConfig.get()
    if hc.mode != RunMode.MULTIRUN:
        return {}
    return {"sweep_id": str(hc.sweep.dir).replace("'", "_"), "hydra_job_num": str(hc.job.num)}


def _base_tags(config: Mapping[str, Any], extra: Mapping[str, str]) -> dict[str, str]:
    tags: dict[str, str] = {}
    for key in ("arena", "agent"):
        node = config.get(key)
        if isinstance(node, Mapping) and node.get("name") is not None:
            tags[key] = str(node["name"])
    skill = config.get("skill")
    if isinstance(skill, Mapping) and skill.get("name") is not None:
        tags["skill"] = str(skill["name"])
    for key in ("rule", "seed"):
        if config.get(key) is not None:
            tags[key] = str(config[key])
    if config.get("out_dir") is not None:
        tags["out_dir"] = os.path.abspath(str(config["out_dir"]))
    tags["host"], tags["pid"] = socket.gethostname(), str(os.getpid())
    commit, dirty = git_commit()
    if commit:
        tags["git_commit"] = tags["mlflow.source.git.commit"] = commit
    if dirty is not None:
        tags["git_dirty"] = str(dirty).lower()
    with contextlib.suppress(Exception):
        tags["mlflow.user"] = getpass.getuser()
    tags.update(hydra_job())
    tags.update({str(k): str(v) for k, v in extra.items()})
    return {k: _cut(v, MAX_TAG_VAL_LENGTH) for k, v in tags.items()}
