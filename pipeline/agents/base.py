"""The agent protocol: what the stages and the skill pipeline need of a learner.

An agent is a plugin (``pipeline/agents/<name>/``) registered under ``cfg.agent.name``
(:mod:`pipeline.agents.registry`). The stages never ask which agent they run: they
validate its config (:meth:`Agent.config`), hand it a :class:`TrainJob` (the arena of M, or
the skill MDP M'), and get back a :class:`Trained` whose :class:`QFunction` acts greedily,
builds the skill RF R' from its Q-values and compares itself with another policy. Saved
models come back through :meth:`Agent.load`.

The agent's config is its structured-config dataclass (:attr:`Agent.schema`, registered
with Hydra as ``agent/<name>_schema``); :func:`pipeline.core.config.structured` validates a
mapping against it.
"""

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from pipeline.arena.discretise import Discretiser
from pipeline.skills.experience import Experience
from pipeline.skills.predicate import Skill
from pipeline.skills.rf import ExitRF


@dataclass
class TrainJob:
    """One training run of an agent.

    Attributes:
        config: The agent's validated config (:meth:`Agent.config`).
        env: What the learner acts in and is evaluated on: an ArenaBatch, or a SkillEnv (M').
        seed: Drives the learner's starts, exploration and network initialisation.
        out_dir: Where the model file goes.
        model_file: Its name in ``out_dir`` (:meth:`Agent.model_file`).
        meta: The record saved with the model (arena, robot, RF, agent, seed, ...).
        specs: ``arena``, ``robot`` and ``rf`` mappings (workers build their own arenas).
        parallel: The ``parallel`` config group; None trains in this process.
        resume: Continue from the checkpoint in ``checkpoint_dir`` (agents that checkpoint).
        make_env: ``num_threads -> `` another env like ``env`` (for a collector of its own).
        checkpoint_dir: Where an agent that checkpoints keeps its resumable state; beside
            ``out_dir``, which holds only finished results. None: no checkpoints.

    """

    config: Any
    env: Any
    seed: int
    out_dir: Path
    model_file: str
    meta: dict[str, Any]
    specs: dict[str, Any] | None = None
    parallel: Mapping[str, Any] | None = None
    resume: bool = False
    make_env: Callable[[int], Any] | None = None
    checkpoint_dir: Path | None = None


class QFunction(Protocol):
    """A learned policy of M (or M') as the stages use it."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Greedy actions (n,) of raw observations (n, 11)."""

    def exits(self, skill: Skill) -> ExitRF:
        """R' of ``skill``: the skill and these Q-values, as the exit rules read them."""

    def agreement(
        self, other: "QFunction", uniform: Experience, visits: Experience
    ) -> dict[str, float]:
        """``agreement_uniform`` / ``agreement_visited`` of greedy actions with ``other``.

        ``uniform``: skill transitions of pi_M's experience (each state or observation once);
        ``visits``: those of greedy pi_M's runs (one per visit). NaN where a set is empty.
        """

    def model_check(self, skill: Skill, exp: Experience, visits: Experience) -> dict[str, float]:
        """The exact-model check of M' on a model of M estimated from ``exp`` ({} if none)."""


@dataclass
class Trained:
    """What a training run gives back (its model file is written already)."""

    q: QFunction
    history: list[dict[str, float]]
    steps: int
    selected_step: int
    wall_s: float
    extra: dict[str, float] = field(default_factory=dict)


class Agent(Protocol):
    """A learner plugin; see the module docstring."""

    name: str
    schema: type
    #: The arrays of ``skill_rf.npz`` (besides ``starts``) that :meth:`thaw` reads.
    rf_arrays: tuple[str, ...]
    #: Modules the tracker process needs for :meth:`log_model`; it imports them while the
    #: stage runs, not at its end (:meth:`~pipeline.tracking.RunLogger.preload`).
    model_modules: tuple[str, ...]

    def config(self, agent: Mapping[str, Any]) -> Any:
        """The validated config of ``cfg.agent`` (fails fast with a ``ValueError``)."""

    def model_file(self, stage: str) -> str:
        """The model file the ``train`` or ``retrain`` stage writes."""

    def states(self, config: Any, n_sensors: int) -> Discretiser | None:
        """The discrete states experience is recorded in (None: raw observations only)."""

    def meta(self, config: Any, n_sensors: int) -> dict[str, Any]:
        """What an artefact of this agent records besides the run's config."""

    def check_skill(self, config: Any, skill: Skill, n_sensors: int) -> None:
        """Refuse a skill the agent cannot represent (``ValueError``), before any work."""

    def check_resume(self, checkpoint_dir: Path, resume: bool) -> None:
        """Refuse ``resume=true`` with nothing to resume in ``checkpoint_dir`` (``ValueError``)."""

    def train(self, job: TrainJob) -> Trained:
        """Train, write ``job.out_dir / job.model_file`` with ``job.meta``; the result."""

    def load(self, path: Path, stage: str) -> tuple[QFunction, dict[str, Any]]:
        """A model file and its meta (``FileNotFoundError`` naming ``stage`` to run)."""

    def freeze(
        self, q: QFunction, rf: ExitRF, exits: Experience, out_dir: Path, meta: dict[str, Any]
    ) -> dict[str, np.ndarray]:
        """Keep R' (``rf = q.exits(skill)``) for the retrain stage.

        Returns the arrays for ``skill_rf.npz``; may write files of its own into ``out_dir``.
        """

    def thaw(
        self, path: Path, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any], skill: Skill
    ) -> tuple[QFunction, dict[str, Any] | None]:
        """R' as :meth:`freeze` kept it, and the meta of any file of its own it read.

        ``path`` is ``skill_rf.npz``, read as ``arrays`` and ``meta``; the caller checks the
        returned meta.
        """

    def log_model(self, tracker: Any, out_dir: Path) -> None:
        """Log the model in ``out_dir`` to MLflow (a :class:`~pipeline.tracking.RunLogger`)."""
