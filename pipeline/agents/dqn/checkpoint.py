"""DQN checkpoints: the whole training state in ``checkpoint.pt`` (atomic writes).

The file lives in the run's checkpoint directory (``<out_dir>.checkpoint``, beside
``out_dir``: :func:`pipeline.core.staging.checkpoint_dir`), so a killed run leaves
``out_dir`` as it was and ``resume=true`` still finds it. The directory is made as a stage's
own (:func:`pipeline.core.staging.make_stage_dir`), so that the stage may remove it later.

Saved: frame and gradient-step counters (:class:`~pipeline.agents.dqn.loop.LoopState`),
network and target network (the ``DQNLoss`` state), Adam state, the epsilon module, the
replay buffer contents (``checkpoint.replay``), torch's RNG, the learning curve, the
policy-selection state and the run's config record. Not saved: the running episodes
(see :mod:`pipeline.agents.dqn.loop`).
"""

import logging
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch

from pipeline.agents.dqn.config import DQNConfig
from pipeline.agents.dqn.model import Learner
from pipeline.agents.learning import Curve, SnapshotSelector
from pipeline.core.io import atomic_path, corrupt
from pipeline.core.staging import make_stage_dir

log = logging.getLogger(__name__)

CHECKPOINT = "checkpoint.pt"


def save_checkpoint(
    path: Path,
    learner: Learner,
    cfg: DQNConfig,
    state: Any,
    curve: Curve,
    selector: SnapshotSelector,
    meta: Mapping[str, Any],
) -> None:
    """Write the whole training state to ``path`` atomically (see the module docstring)."""
    ckpt = {
        "meta": _comparable(meta),
        "state": vars(state).copy(),
        "loss": learner.loss.state_dict(),
        "optim": learner.optim.state_dict(),
        "egreedy": learner.egreedy.state_dict(),
        "buffer": learner.buffer.state_dict() if cfg.checkpoint.replay else None,
        "torch_rng": torch.get_rng_state(),
        "history": curve.history,
        "wall_s": curve.elapsed(),
        "selector": {
            "best_score": selector.best_score,
            "best_q": selector.best_q,
            "best_step": selector.best_step,
            "scores": selector.scores,
        },
    }
    make_stage_dir(path.parent)
    with atomic_path(path) as tmp:
        torch.save(ckpt, tmp)
    log.info("checkpoint at step %d -> %s", state.frames, path)


def _comparable(meta: Mapping[str, Any]) -> dict[str, Any]:
    """The run config without the keys a resumed run may change (the budget)."""
    agent = {k: v for k, v in dict(meta.get("agent", {})).items() if k != "total_steps"}
    return {**meta, "agent": agent}


def check_resume(directory: Path, resume: bool) -> None:
    """Refuse ``resume=true`` when ``directory`` holds no checkpoint (before any work)."""
    if resume and not (directory / CHECKPOINT).is_file():
        raise ValueError(
            f"resume=true but {directory / CHECKPOINT} does not exist: run without resume "
            "(or point out_dir at the interrupted run)"
        )


def load_checkpoint(
    path: Path,
    learner: Learner,
    curve: Curve,
    selector: SnapshotSelector,
    meta: Mapping[str, Any],
) -> dict[str, Any]:
    """Restore what :func:`save_checkpoint` wrote into fresh learner parts.

    Returns the loop counters (the fields of ``LoopState``).

    Raises:
        ValueError: if the checkpoint belongs to another config (arena, agent, seed, ...).

    """
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=False)
        saved, now = ckpt["meta"], _comparable(meta)
    except Exception as e:  # damaged bytes make torch raise almost anything (IndexError, ...)
        raise corrupt(path, e) from None
    differ = sorted(k for k in saved.keys() | now.keys() if saved.get(k) != now.get(k))
    if differ:
        raise ValueError(
            f"resume=true: {path} was written with another {', '.join(differ)} config; "
            "resume with the same config (only agent.total_steps may change) or run anew"
        )
    learner.loss.load_state_dict(ckpt["loss"])
    learner.optim.load_state_dict(ckpt["optim"])
    learner.egreedy.load_state_dict(ckpt["egreedy"])
    if ckpt["buffer"] is not None:
        learner.buffer.load_state_dict(ckpt["buffer"])
    torch.set_rng_state(ckpt["torch_rng"])
    curve.history = ckpt["history"]
    curve.start -= ckpt["wall_s"]
    sel = ckpt["selector"]
    selector.best_score, selector.best_q = sel["best_score"], sel["best_q"]
    selector.best_step, selector.scores = sel["best_step"], sel["scores"]
    state = ckpt["state"]
    curve.last_step = state["frames"]
    log.info(
        "resumed from %s at step %d (%d gradient steps, %d transitions in the replay buffer)",
        path,
        state["frames"],
        state["grad_steps"],
        len(learner.buffer),
    )
    return state
