"""Structured-config schemas: Hydra validates every config group against these.

A wrong type or an unknown key fails at start-up with Hydra's message naming the key;
value ranges (a negative learning rate, an empty budget) are checked by the components'
own constructors (the agents' config dataclasses, :class:`~pipeline.rewards.UniversalRF`,
:func:`~pipeline.arena.layout.validate_layout`, ...), which the train stage builds before
Ray or MLflow start.

Imported for its side effect: :func:`register` stores the schemas in Hydra's ConfigStore
(``config_schema`` for the primary config, ``agent/<name>_schema`` for each built-in agent:
its own config dataclass, declared once in its package).
"""

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from pipeline.agents import registry


@dataclass
class CylinderSchema:
    """A round obstacle of an arena layout."""

    centre: list[float] = MISSING
    radius: float = MISSING


@dataclass
class WallSchema:
    """A rectangular wall of an arena layout."""

    start: list[float] = MISSING
    end: list[float] = MISSING
    thickness: float = MISSING


@dataclass
class StartSchema:
    """The start region of an arena layout."""

    x: list[float] = MISSING
    y: list[float] = MISSING
    yaw: list[float] = MISSING


@dataclass
class ArenaSchema:
    """``conf/arena/*.yaml``."""

    name: str = MISSING
    copies: int = MISSING
    boundary: list[float] = MISSING
    light: list[float] = MISSING
    start: StartSchema = MISSING
    cylinders: list[CylinderSchema] = field(default_factory=list)
    walls: list[WallSchema] = field(default_factory=list)


@dataclass
class ActionSchema:
    """One discrete action of the robot."""

    name: str = MISSING
    turn: float = MISSING


@dataclass
class RobotSchema:
    """``conf/robot/*.yaml``."""

    radius: float = MISSING
    step: float = MISSING
    actions: list[ActionSchema] = MISSING
    sensor_angles: list[float] = MISSING
    sensor_range: float = MISSING


@dataclass
class RFSchema:
    """``conf/rf/*.yaml``: the universal RF."""

    k_min: float = MISSING
    k_max: float = MISSING
    max_steps: int = MISSING


@dataclass
class ParallelSchema:
    """``conf/parallel/*.yaml``: Ray arena workers."""

    workers: int = 0
    address: str | None = None
    num_cpus: int | None = None
    cpus_per_worker: float = 1.0
    ray_threads: int = 0
    round_ticks: int = 50
    max_restarts: int = 3
    round_timeout_s: float = 300.0


@dataclass
class TrackingSchema:
    """``conf/tracking/*.yaml``: MLflow."""

    enabled: bool = True
    uri: str | None = None
    experiment: str = "urf-study"
    sweep_id: str | None = None


@dataclass
class EvalSchema:
    """The ``eval`` block of ``conf/config.yaml``."""

    episodes: int = 200
    seed: int = 12345
    trajectories: int = 20
    paired: int = 1000  # paired starts of the Hypothesis 2 measures (the verify stage's h2)


@dataclass
class ConfigSchema:
    """The primary config, ``conf/config.yaml``."""

    arena: ArenaSchema = MISSING
    agent: Any = MISSING  # validated by the agent's own schema (agent/<name>_schema)
    robot: RobotSchema = MISSING
    rf: RFSchema = MISSING
    parallel: ParallelSchema = MISSING
    tracking: TrackingSchema = MISSING
    eval: EvalSchema = field(default_factory=EvalSchema)
    seed: int = 0
    out_dir: str = MISSING
    resume: bool = False  # continue from out_dir/checkpoint.pt (agents that checkpoint)


def register() -> None:
    """Store the schemas in Hydra's ConfigStore (idempotent)."""
    cs = ConfigStore.instance()
    cs.store(name="config_schema", node=ConfigSchema)
    for name, schema in registry.schemas().items():
        cs.store(group="agent", name=f"{name}_schema", node=schema)


register()
