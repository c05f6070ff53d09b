"""A third agent plugs in through the registry alone: train -> extract -> retrain -> verify.

The toy agent acts uniformly at random and believes every Q-value is 0. It implements only
the agent face of :mod:`pipeline.agents.base` (config, model file, states, meta, train,
load, save, resume check, model logging; its policy: act, values, gamma, no table). It is
registered here (its config schema in Hydra's ConfigStore as ``agent=random``, the agent in
:mod:`pipeline.agents.registry`); no stage or skill module knows it.
"""

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hydra.core.config_store import ConfigStore
from support import compose_config

from pipeline.agents import registry
from pipeline.agents.base import Trained, TrainJob
from pipeline.core.config import structured
from pipeline.core.io import save_json
from pipeline.stages import extract, retrain, train, verify

ARENA = ["arena=corridor", "arena.copies=8", "tracking=off", "seed=3"]


@dataclass
class RandomConfig:
    """``agent=random``: the keys every stage reads of an agent, and a budget."""

    name: str = "random"
    total_steps: int = 64
    gamma: float = 0.98
    select_episodes: int = 0
    select_by: str = "success"  # retrain sets it to "return"


class RandomQ:
    """Uniformly random actions; every Q-value is 0."""

    gamma = 0.98
    table = None

    def __init__(self, seed: int, n_actions: int):
        self.rng, self.n_actions = np.random.default_rng(seed), n_actions

    def act(self, obs):
        return self.rng.integers(0, self.n_actions, len(obs))

    def values(self, obs):
        return np.zeros((len(obs), self.n_actions))


class RandomAgent:
    name = "random"
    schema = RandomConfig
    model_modules = ()

    def config(self, agent):
        return structured(RandomConfig, agent)

    def model_file(self, stage):
        return f"{stage}_policy.json"

    def states(self, config, n_sensors):
        return None

    def meta(self, config, n_sensors):
        return {}

    def check_resume(self, out_dir, resume):
        if resume:
            raise ValueError("the random agent has nothing to resume")

    def train(self, job: TrainJob) -> Trained:
        t0 = time.perf_counter()
        steps = job.config.total_steps
        history = [{"step": float(steps), "train/success_rate": 0.0, "train/return": 0.0}]
        q = RandomQ(job.seed, job.env.robot.n_actions)
        self.save(q, job.out_dir / job.model_file, job.meta)
        return Trained(q, history, steps, steps, max(time.perf_counter() - t0, 1e-6))

    def save(self, q, path: Path, meta):
        save_json(path, {"meta": dict(meta)})

    def load(self, path: Path, stage):
        meta = json.loads(path.read_text())["meta"]
        return RandomQ(meta["seed"], len(meta["robot"]["actions"])), meta

    def log_model(self, tracker, out_dir):
        pass


@pytest.fixture(scope="module")
def random_agent():
    registry.register(RandomAgent())
    ConfigStore.instance().store(group="agent", name="random", node=RandomConfig)
    yield
    registry._agents.pop("random")


def test_a_registered_agent_runs_every_stage_of_the_study(random_agent, tmp_path):
    dirs = {s: tmp_path / s for s in ("train", "extract", "paper", "exit_value", "verify")}
    agent = ["agent=random", *ARENA]
    metrics = train.run(
        compose_config(*agent, f"out_dir={dirs['train']}", "eval.episodes=8", "eval.trajectories=2")
    )
    assert (
        0 <= metrics["eval/success_rate"] <= 1 and (dirs["train"] / "train_policy.json").is_file()
    )
    extract.run(
        compose_config(
            *agent,
            f"train_dir={dirs['train']}",
            f"out_dir={dirs['extract']}",
            "rollout.episodes=16",
            config_name="extract",
        )
    )
    for rule in ("paper", "exit_value"):
        retrain.run(
            compose_config(
                *agent,
                f"rule={rule}",
                f"extract_dir={dirs['extract']}",
                f"out_dir={dirs[rule]}",
                "eval.episodes=8",
                config_name="retrain",
            )
        )
        assert (dirs[rule] / "retrain_policy.json").is_file()
    assert (dirs["extract"] / "extract_policy.json").is_file()  # R': pi_M itself, kept
    out = verify.run(
        compose_config(
            *agent,
            f"train_dir={dirs['train']}",
            f"extract_dir={dirs['extract']}",
            *[f"retrain_dirs.{rule}={dirs[rule]}" for rule in ("paper", "exit_value")],
            f"out_dir={dirs['verify']}",
            "eval.episodes=8",
            "eval.paired=8",
            config_name="verify",
        )
    )
    assert 0 <= out["skill/paper/composite_success"] <= 1
    assert "no exact-model check" in (dirs["verify"] / "verify.md").read_text()


def test_an_unknown_agent_is_refused_with_the_known_ones():
    with pytest.raises(ValueError, match="agent 'nope' is unknown; known: dqn, qlearning"):
        registry.get("nope")
