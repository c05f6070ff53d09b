"""A third agent plugs in through the registry alone: train -> extract -> retrain -> verify.

The toy agent acts uniformly at random and believes every Q-value is 0. It is registered
here (its config schema in Hydra's ConfigStore as ``agent=random``, the agent in
:mod:`pipeline.agents.registry`); no stage module knows it.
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
from pipeline.runtime.lifecycle import extract, retrain, train, verify
from pipeline.skills.h2.checks import policy_agreement_pair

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

    def __init__(self, seed: int, n_actions: int):
        self.rng, self.n_actions = np.random.default_rng(seed), n_actions

    def act(self, obs):
        return self.rng.integers(0, self.n_actions, len(obs))

    def exits(self, skill):
        return ZeroExits(skill, self.n_actions)

    def agreement(self, other, uniform, visits):
        return policy_agreement_pair(self.act, other.act, uniform.obs, visits.obs)

    def model_check(self, skill, exp, visits):
        return {}


@dataclass
class ZeroExits:
    skill: object
    n_actions: int
    gamma: float = 0.98

    def in_skill(self, obs):
        return self.skill.holds(obs)

    def q_sa(self, obs, a):
        return np.zeros(len(a))

    def value(self, obs):
        return np.zeros(len(obs))


class RandomAgent:
    name = "random"
    schema = RandomConfig
    rf_arrays = ()
    model_modules = ()

    def config(self, agent):
        return structured(RandomConfig, agent)

    def model_file(self, stage):
        return f"{stage}_policy.json"

    def states(self, config, n_sensors):
        return None

    def meta(self, config, n_sensors):
        return {}

    def check_skill(self, config, skill, n_sensors):
        pass

    def check_resume(self, out_dir, resume):
        if resume:
            raise ValueError("the random agent has nothing to resume")

    def train(self, job: TrainJob) -> Trained:
        t0 = time.perf_counter()
        save_json(job.out_dir / job.model_file, {"meta": job.meta})
        steps = job.config.total_steps
        history = [{"step": float(steps), "train/success_rate": 0.0, "train/return": 0.0}]
        q = RandomQ(job.seed, job.env.robot.n_actions)
        return Trained(q, history, steps, steps, max(time.perf_counter() - t0, 1e-6))

    def load(self, path: Path, stage):
        meta = json.loads(path.read_text())["meta"]
        return RandomQ(meta["seed"], len(meta["robot"]["actions"])), meta

    def freeze(self, q, rf, exits, out_dir, meta):
        return {}

    def thaw(self, path, arrays, meta, skill):
        return RandomQ(meta["seed"], len(meta["robot"]["actions"])), None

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
