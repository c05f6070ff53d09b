"""Parallel DQN experience with the project's own Ray arena workers (``parallel=ray``).

Choice: not TorchRL's ``RayCollector`` but the project's scheme (one PyBullet client of K
copies per Ray actor, CPUs reserved in one placement group by
:func:`pipeline.core.parallel.start_actors`, the same ``parallel.*`` keys as the tabular
agent). Each :class:`DQNWorker` runs a TorchRL ``Collector`` over its own
:class:`~pipeline.arena.torchrl_env.ArenaTorchEnv` with its own copy of the acting policy
(``QValueActor`` + ``EGreedyModule``). A round: the learner ``ray.put``s the network
weights and epsilon once, every worker collects ``ticks_per_batch x K`` frames.

Rounds are pipelined: as soon as round r arrives the learner starts round r+1 on the
current weights and only then learns from round r, so collection (on the workers) and
gradient steps (in the learner) overlap; the acting weights are one round stale. The
order of operations is fixed, so a seed gives the same numbers.
"""

from collections.abc import Mapping
from typing import Any

import ray
import torch
from omegaconf import OmegaConf
from ray.exceptions import RayActorError
from tensordict import TensorDictBase

from pipeline.agents.dqn.config import DQNConfig
from pipeline.agents.dqn.model import (
    Learner,
    make_actor,
    make_collector,
    make_explorer,
    make_qnet,
    seed_of,
)
from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.torchrl_env import ArenaTorchEnv
from pipeline.core.parallel import start_actors, stop_actors


class DQNWorker:
    """A Ray actor: one batched env and a TorchRL ``Collector`` acting with its policy copy."""

    def __init__(
        self,
        specs: Mapping[str, Any],
        agent: Mapping[str, Any],
        seed: list[int],
        num_threads: int,
    ):
        torch.set_num_threads(1)
        torch.manual_seed(seed_of([*seed, 1]))
        cfg = DQNConfig.from_dict(agent)
        batch = make_arena_batch(
            specs["arena"], robot=specs["robot"], rf=specs["rf"], num_threads=num_threads
        )
        env = ArenaTorchEnv(batch)
        env.set_seed(seed_of(seed))
        n_actions = batch.robot.n_actions
        self.net = make_qnet(2 + batch.robot.n_sensors, n_actions, cfg.network.hidden)
        self.explorer = make_explorer(make_actor(self.net, n_actions), cfg, n_actions)
        self.collector = make_collector(env, self.explorer, cfg)
        self.batches = iter(self.collector)

    def collect(self, weights: Mapping[str, torch.Tensor], eps: float) -> TensorDictBase:
        """One batch acting with ``weights`` and exploration ``eps``."""
        self.net.load_state_dict(weights)
        self.explorer[-1].eps.fill_(eps)
        return next(self.batches)


class RaySource:
    """W :class:`DQNWorker` actors as one experience source (see the module docstring)."""

    def __init__(
        self,
        specs: Mapping[str, Any],
        cfg: DQNConfig,
        seed: list[int],
        parallel: Mapping[str, Any],
    ):
        self.timeout_s = float(parallel["round_timeout_s"])
        agent = OmegaConf.to_container(OmegaConf.structured(cfg))
        self.group, self.actors = start_actors(
            DQNWorker,
            lambda i: (specs, agent, [*seed, i], int(parallel["ray_threads"])),
            int(parallel["workers"]),
            float(parallel["cpus_per_worker"]),
        )
        self.pending: list[Any] | None = None

    def _launch(self, learner: Learner) -> list[Any]:
        weights = ray.put({k: v.detach().clone() for k, v in learner.net.state_dict().items()})
        eps = float(learner.egreedy.eps)
        return [a.collect.remote(weights, eps) for a in self.actors]

    def next(self, learner: Learner) -> TensorDictBase:
        """Round r's batches (all workers, concatenated); round r+1 starts before returning."""
        pending = self.pending or self._launch(learner)
        try:
            batches = ray.get(pending, timeout=self.timeout_s)
        except ray.exceptions.GetTimeoutError:
            raise RuntimeError(
                f"no DQN collection round within {self.timeout_s:.0f} s "
                "(parallel.round_timeout_s); is the cluster overloaded?"
            ) from None
        except RayActorError as e:
            raise RuntimeError(
                f"a Ray DQN collection worker died: {str(e).splitlines()[0]}"
            ) from None
        self.pending = self._launch(learner)
        return torch.cat(batches, dim=0)

    def close(self) -> None:
        """Stop the workers and give their CPUs back."""
        stop_actors(self.group, self.actors)
