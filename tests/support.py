"""Helpers shared by the tests (``tests/`` is on ``sys.path``: ``pythonpath`` in pyproject)."""

from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import pipeline.schema  # noqa: F401  (registers the config schemas)
from pipeline.arena.layout import LayoutError
from pipeline.config import CONF_DIR

ARENA_IDS = ["urf/Obstacles-v0", "urf/WallHole-v0", "urf/Corridor-v0", "urf/Open-v0"]


def random_free_poses(env, rng: np.random.Generator, n: int):
    """Yield (pose, observation) for ``n`` random collision-free poses inside the boundary."""
    xmin, ymin, xmax, ymax = env.layout.boundary
    found = 0
    while found < n:
        pose = (rng.uniform(xmin, xmax), rng.uniform(ymin, ymax), rng.uniform(-np.pi, np.pi))
        try:
            obs, _ = env.reset(options={"pose": pose})
        except LayoutError:
            continue
        found += 1
        yield pose, obs


#: A DQN that trains in seconds (any stage composing ``conf/agent/dqn.yaml``).
TINY_DQN = [
    "agent=dqn",
    "agent.total_steps=2048",
    "agent.network.hidden=[32,32]",
    "agent.buffer.size=10000",
    "agent.buffer.batch_size=64",
    "agent.buffer.warmup_frames=256",
    "agent.collector.ticks_per_batch=8",
    "agent.collector.epsilon_frames=1024",
    "agent.log_every_steps=512",
    "agent.checkpoint.every_steps=0",
]


def compose_config(*overrides: str, config_name: str = "config"):
    """A stage's Hydra config (``conf/<config_name>.yaml``) with ``overrides``, as it sees it."""
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return compose(config_name, overrides=list(overrides))


TRAIN_OUTPUTS = ("metrics.json", "learning_curve.csv", "learning_curve.png", "arena.png")
TRAIN_METRICS = (
    "eval/success_rate",
    "eval/mean_return",
    "eval/mean_steps",
    "train/steps",
    "train/wall_s",
    "perf/steps_per_s",
)


def check_train_outputs(out: Path, metrics: dict, model: str, keys: tuple = ()) -> dict:
    """Assert the train stage wrote every artefact (``model``: the agent's own) and metric.

    Returns the saved ``metrics.json``.
    """
    import json

    for name in (model, *TRAIN_OUTPUTS, "trajectories.png"):
        assert (out / name).stat().st_size > 0, name
    saved = json.loads((out / "metrics.json").read_text())
    assert saved == pytest.approx(metrics)
    for key in (*TRAIN_METRICS, *keys):
        assert key in saved, key
    return saved


def config_group(group: str, option: str) -> dict:
    """One composed config group as a plain dict (defaults lists resolved)."""
    cfg = compose_config(f"{group}={option}")
    return OmegaConf.to_container(cfg[group], resolve=True)
