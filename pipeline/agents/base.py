"""The agent face: what a learner is, and all the stages and the skill pipeline ask of it.

An agent is a plugin (``pipeline/agents/<name>/``) registered under ``cfg.agent.name``
(:mod:`pipeline.agents.registry`). The stages never ask which agent they run: they
validate its config (:meth:`Agent.config`), hand it a :class:`TrainJob` (the arena of M, or
the skill MDP M') and get back a :class:`Trained` whose :class:`QFunction` acts greedily
and gives its Q-values: of raw observations, and of its discrete states when it has a
discretiser (:meth:`Agent.states`; its Q-table is then :class:`TableQ`). Saved models come
back through :meth:`Agent.load`. The skill pipeline (:mod:`pipeline.skills`) builds R',
agreement and the exact-model check from this face alone; no agent knows of skills.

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
    """A learned policy of M (or M') as the stages and the skill pipeline use it."""

    #: The discount it was learned with.
    gamma: float
    #: Its Q-table ``[S, A]`` over the agent's discrete states; None for an agent on raw
    #: observations.
    table: np.ndarray | None

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Greedy actions (n,) of raw observations (n, 11)."""

    def values(self, obs: np.ndarray) -> np.ndarray:
        """Q-values (n, A) of raw observations (n, 11), float64, in the units of eq. 1."""


@dataclass(frozen=True, eq=False)
class TableQ:
    """The :class:`QFunction` of a Q-table over a discretisation.

    Attributes:
        table: The Q-table ``[S, A]``.
        disc: The discretisation its rows are indexed by.
        gamma: The discount it was learned with.

    """

    table: np.ndarray
    disc: Discretiser
    gamma: float

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Greedy actions (ties: the lowest action index)."""
        return np.argmax(self.table[self.disc(obs)], axis=1)

    def values(self, obs: np.ndarray) -> np.ndarray:
        """The table's rows of the discretised observations."""
        return np.asarray(self.table[self.disc(obs)], dtype=np.float64)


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
    #: Modules the tracker process needs for :meth:`log_model`; it imports them while the
    #: stage runs, not at its end (:meth:`~pipeline.tracking.RunLogger.preload`).
    model_modules: tuple[str, ...]

    def config(self, agent: Mapping[str, Any]) -> Any:
        """The validated config of ``cfg.agent`` (fails fast with a ``ValueError``)."""

    def model_file(self, stage: str) -> str:
        """The model file the ``train``, ``extract`` or ``retrain`` stage writes.

        ``extract`` writes one only for an agent without discrete states: its R' is pi_M
        itself (:mod:`pipeline.skills.kept`).
        """

    def states(self, config: Any, n_sensors: int) -> Discretiser | None:
        """The discrete states experience is recorded in (None: raw observations only)."""

    def meta(self, config: Any, n_sensors: int) -> dict[str, Any]:
        """What an artefact of this agent records besides the run's config."""

    def check_resume(self, checkpoint_dir: Path, resume: bool) -> None:
        """Refuse ``resume=true`` with nothing to resume in ``checkpoint_dir`` (``ValueError``)."""

    def train(self, job: TrainJob) -> Trained:
        """Train, write ``job.out_dir / job.model_file`` with ``job.meta``; the result."""

    def load(self, path: Path, stage: str) -> tuple[QFunction, dict[str, Any]]:
        """A model file and its meta (``FileNotFoundError`` naming ``stage`` to run)."""

    def save(self, q: QFunction, path: Path, meta: Mapping[str, Any]) -> None:
        """Write ``q`` (one this agent made) as a model file at ``path`` with ``meta``."""

    def log_model(self, tracker: Any, out_dir: Path) -> None:
        """Log the model in ``out_dir`` to MLflow (a :class:`~pipeline.tracking.RunLogger`)."""
