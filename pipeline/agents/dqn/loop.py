"""The DQN training loop: collect a batch, store it, take gradient steps, select, checkpoint.

One straight loop (:func:`learn`) over an experience *source*: :class:`LocalSource` (a
TorchRL ``Collector`` over the batched env in this process, ``parallel.workers=0``) or
:class:`~pipeline.agents.dqn.ray_source.RaySource` (W Ray workers, each a ``Collector`` over its
own env). Per batch of ``ticks_per_batch x K`` frames (x W): the epsilon schedule advances
by the frames collected, the transitions go into the replay buffer, and once
``buffer.warmup_frames`` are stored one gradient step (double DQN, smooth-L1, reward scaled
by ``loss.reward_scale`` inside the loss only) follows every ``frames_per_grad_step``
frames, each followed by a soft target update.

Under the universal RF an episode's return is the reward of its last step (eq. 1 pays only
on termination), so the learning curve reads returns off the ``done`` transitions.

**Checkpoint** (``checkpoint.pt`` in the job's ``checkpoint_dir``, beside ``out_dir``;
atomic, every ``checkpoint.every_steps`` frames; none without a ``checkpoint_dir``): frame and
gradient-step counters, network and target network, Adam state, the epsilon module, the
replay buffer (``checkpoint.replay``), torch's RNG, the learning curve and the
policy-selection state. ``resume=true`` continues from it. Lost on resume: the episodes
running at the checkpoint (every copy starts a fresh episode, from a start generator
reseeded with ``[seed, frames]``), so a resumed run continues the same learner but does not
repeat the uninterrupted run's numbers. The stage removes the checkpoint once the run's
``out_dir`` is complete (:func:`pipeline.runtime.lifecycle.tracked_stage`).
"""

import contextlib
import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase

from pipeline.agents.dqn.checkpoint import CHECKPOINT, load_checkpoint, save_checkpoint
from pipeline.agents.dqn.config import DQNConfig
from pipeline.agents.dqn.loss import dqn_loss
from pipeline.agents.dqn.model import (
    Learner,
    make_collector,
    make_learner,
    make_qnet,
    net_policy,
    seed_of,
)
from pipeline.agents.learning import (
    Curve,
    Score,
    SnapshotSelector,
    linear_schedule,
    success_rate,
    validation_score,
)
from pipeline.arena.episodes import ArenaBatch
from pipeline.arena.evaluate import Policy
from pipeline.arena.torchrl_env import ArenaTorchEnv, ObsTransform

log = logging.getLogger(__name__)

#: What the replay buffer keeps of a collected transition.
KEYS = (
    "observation",
    "action",
    ("next", "observation"),
    ("next", "reward"),
    ("next", "done"),
    ("next", "terminated"),
)
N_STEP_KEYS = ("steps_to_next_obs",)  # with loss.n_steps > 1


@dataclass
class DQNResult:
    """The selected network, its learning curve and the scores that selected it."""

    net: torch.nn.Module
    history: list[dict[str, float]] = field(default_factory=list)
    selection: list[tuple[int, float]] = field(default_factory=list)
    selected_step: int = 0
    steps: int = 0
    grad_steps: int = 0
    wall_s: float = 0.0
    learn_s: float = 0.0  # of wall_s, in gradient steps
    replay_size: int = 0  # transitions in the replay buffer at the end


class NetSelector(SnapshotSelector):
    """Policy selection over network snapshots (state dicts)."""

    def __init__(
        self,
        batch: ArenaBatch | None,
        net: torch.nn.Module,
        starts: np.ndarray,
        score: Score = success_rate,
    ):
        super().__init__(batch, starts, score)
        self.net, self.transform = net, ObsTransform.for_batch(batch) if batch else None

    def policy(self, q: Any) -> Policy:
        """Greedy policy of the live network (``q`` is the network)."""
        return net_policy(q, self.transform)

    def snapshot(self, q: Any) -> Any:
        """A detached copy of the network's weights."""
        return {k: v.detach().clone() for k, v in q.state_dict().items()}


class LocalSource:
    """A TorchRL ``Collector`` over one batched env in this process (shares the policy)."""

    def __init__(self, env: ArenaTorchEnv, learner: Learner, cfg: DQNConfig):
        self.env = env
        self.collector = make_collector(env, learner.explorer, cfg)
        self.batches = iter(self.collector)

    def next(self, learner: Learner) -> TensorDictBase:
        """The next batch, collected with the current weights and epsilon."""
        return next(self.batches)

    def close(self) -> None:
        """Stop the collector and release the env."""
        self.collector.shutdown()
        self.env.close(raise_if_closed=False)


def grad_step(
    learner: Learner, cfg: DQNConfig, loss_of: Callable[[Any], torch.Tensor] | None = None
) -> float:
    """One Adam step on a replay sample, then a soft target update; returns the loss.

    The loss of the sample is ``DQNLoss``'s, computed as plain tensor maths (:mod:`.loss`);
    ``loss_of`` replaces it (e.g. ``lambda s: learner.loss(s)["loss"]``, TorchRL's own).
    """
    sample = learner.buffer.sample()
    sample.set(("next", "reward"), sample.get(("next", "reward")) * cfg.loss.reward_scale)
    if loss_of is None:
        loss = dqn_loss(
            learner.net, learner.loss, sample, cfg.loss.double_dqn, cfg.loss.loss_function
        )
    else:
        loss = loss_of(sample)
    learner.optim.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(learner.loss.parameters(), cfg.optim.max_grad_norm)
    learner.optim.step()
    learner.target.step()
    return float(loss.detach())


def store(data: TensorDictBase, learner: Learner, cfg: DQNConfig, curve: Curve) -> int:
    """Put a collected batch into the replay buffer and note its finished episodes.

    Returns the number of frames in the batch.
    """
    done = data.get(("next", "done")).reshape(-1)
    curve.episodes(
        data.get(("next", "reward")).reshape(-1)[done].tolist(),
        data.get(("next", "reached")).reshape(-1)[done].tolist(),
    )
    keys = KEYS + N_STEP_KEYS if cfg.loss.n_steps > 1 else KEYS
    learner.buffer.extend(data.select(*keys).reshape(-1))
    return data.numel()


def learn_from_replay(learner: Learner, cfg: DQNConfig, state: "LoopState", frames: int) -> None:
    """The gradient steps that ``frames`` new frames are owed (one per frames_per_grad_step)."""
    state.owed += frames / cfg.collector.frames_per_grad_step
    t0 = time.perf_counter()
    losses = [grad_step(learner, cfg) for _ in range(int(state.owed))]
    state.learn_s += time.perf_counter() - t0
    state.grad_steps += len(losses)
    state.owed -= len(losses)
    state.loss = float(np.mean(losses)) if losses else state.loss


@dataclass
class LoopState:
    """The counters a checkpoint carries besides the TorchRL modules."""

    frames: int = 0
    grad_steps: int = 0
    owed: float = 0.0  # gradient steps due but not taken yet (fractional)
    last_select: int = 0
    last_checkpoint: int = 0
    greedy: float = float("nan")
    loss: float = float("nan")
    learn_s: float = 0.0


def learn(
    source: Any,
    learner: Learner,
    cfg: DQNConfig,
    selector: NetSelector,
    checkpoints: Path | None,
    state: LoopState,
    curve: Curve,
    meta: Mapping[str, Any],
) -> DQNResult:
    """Train until ``cfg.total_steps`` frames; see the module docstring."""
    net = learner.net
    while state.frames < cfg.total_steps:
        eps = linear_schedule(
            cfg.collector.epsilon_start,
            cfg.collector.epsilon_end,
            state.frames / cfg.collector.epsilon_frames,
        )
        learner.egreedy.eps.fill_(eps)
        n = store(source.next(learner), learner, cfg, curve)
        state.frames += n
        if len(learner.buffer) >= cfg.buffer.warmup_frames:
            learn_from_replay(learner, cfg, state, n)
        last = state.frames >= cfg.total_steps
        if cfg.select_episodes and (
            state.frames - state.last_select >= cfg.select_every_steps or last
        ):
            state.last_select = state.frames
            state.greedy = selector.offer(net, state.frames)
        before = len(curve.history)
        rate = ("train/lr", cfg.optim.lr)
        curve.point(state.frames, eps, rate, state.greedy, last, selector.seconds)
        if len(curve.history) > before:
            curve.history[-1].update(
                {"train/loss": state.loss, "train/grad_steps": float(state.grad_steps)}
            )
        if (
            checkpoints is not None
            and cfg.checkpoint.every_steps
            and state.frames - state.last_checkpoint >= cfg.checkpoint.every_steps
            and not last
        ):
            state.last_checkpoint = state.frames
            save_checkpoint(checkpoints / CHECKPOINT, learner, cfg, state, curve, selector, meta)
    result = DQNResult(
        net,
        history=curve.history,
        selection=selector.scores,
        selected_step=state.frames,
        steps=state.frames,
        grad_steps=state.grad_steps,
        wall_s=curve.elapsed(),
        learn_s=state.learn_s,
        replay_size=len(learner.buffer),
    )
    if selector.best_q is not None:
        final = make_qnet(net[0].in_features, net[-1].out_features, cfg.network.hidden)
        final.load_state_dict(selector.best_q)
        result.net, result.selected_step = final, selector.best_step
        log.info(
            "selected the greedy policy of step %d (validation %s %.3f)",
            selector.best_step,
            cfg.select_by,
            selector.best_score,
        )
    return result


def train_dqn(
    cfg: DQNConfig,
    batch: ArenaBatch,
    specs: Mapping[str, Any],
    seed: int,
    checkpoints: Path | None,
    resume: bool,
    parallel: Mapping[str, Any] | None = None,
    meta: Mapping[str, Any] | None = None,
    make_batch: Callable[[int], Any] | None = None,
) -> DQNResult:
    """Train a DQN; ``batch`` (the caller's arena copies) serves policy selection only.

    Args:
        cfg: the agent config.
        batch: arena copies for the greedy validation episodes.
        specs: ``arena``, ``robot``, ``rf`` config mappings (each source builds its envs).
        seed: drives torch, the validation starts and the env starts.
        checkpoints: the directory of ``checkpoint.pt`` (None: no checkpoints).
        resume: continue from ``checkpoints/checkpoint.pt``.
        parallel: the ``parallel`` group; ``workers > 0`` collects with Ray workers.
        meta: the run's config record; a checkpoint made under another one is refused
            (``agent.total_steps`` may differ: a resumed run may get a larger budget).
        make_batch: ``num_threads -> `` an ArenaBatch-like env to collect from instead of
            the arena of ``specs`` (the retrain stage's skill MDP M'); in-process only.

    Raises:
        ValueError: for ``make_batch`` with Ray collection workers.

    """
    from pipeline.arena.episodes import make_arena_batch

    torch.set_num_threads(cfg.torch_threads)
    torch.manual_seed(seed)
    n_obs, n_actions = 2 + batch.robot.n_sensors, batch.robot.n_actions
    learner = make_learner(n_obs, n_actions, cfg)
    rng = np.random.default_rng(seed)
    starts = batch.sample_starts(rng, cfg.select_episodes)
    selector = NetSelector(batch, learner.net, starts, validation_score(cfg))
    curve = Curve(cfg, cfg.total_steps)  # type: ignore[arg-type]
    state = LoopState()
    if resume:
        if checkpoints is None:
            raise ValueError("resume=true needs a checkpoint directory")
        path = checkpoints / CHECKPOINT
        state = LoopState(**load_checkpoint(path, learner, curve, selector, meta or {}))
    env_seed = [seed, state.frames]
    parallel = parallel or {}
    workers = int(parallel.get("workers", 0))
    if make_batch is not None and workers:
        raise ValueError(
            "this DQN collects from its own environment in-process: use parallel.workers=0"
        )
    if make_batch is None:

        def make_batch(num_threads: int) -> ArenaBatch:
            return make_arena_batch(
                specs["arena"], robot=specs["robot"], rf=specs["rf"], num_threads=num_threads
            )

    with contextlib.ExitStack() as stack:
        if workers == 0:
            env = ArenaTorchEnv(make_batch(int(parallel.get("ray_threads", 0))))
            env.set_seed(seed_of(env_seed))
            source: Any = LocalSource(env, learner, cfg)
        else:
            from pipeline.agents.dqn.ray_source import RaySource
            from pipeline.core.parallel import ray_session

            stack.enter_context(ray_session(parallel))
            source = RaySource(specs, cfg, env_seed, parallel)
            log.info("%d Ray DQN collection workers x %d copies", workers, batch.copies)
        stack.callback(source.close)
        return learn(source, learner, cfg, selector, checkpoints, state, curve, meta or {})
