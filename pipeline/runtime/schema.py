"""Structured-config schemas: Hydra validates every config group against these.

A wrong type or an unknown key fails at start-up with Hydra's message naming the key;
value ranges (a negative learning rate, an empty budget) are checked by the components'
own constructors (the agents' config dataclasses, :class:`~pipeline.rewards.universal.UniversalRF`,
:func:`~pipeline.arena.layout.validate_layout`, ...), which the train stage builds before
Ray or MLflow start.

:func:`register` stores the schemas in Hydra's ConfigStore (every stage main calls it, through
:func:`~pipeline.runtime.lifecycle.stage_main`, before Hydra composes its config)
(``<stage>_schema`` for each stage's primary config — ``config_schema`` is train's —, and
``agent_<name>_schema`` for each built-in agent: its own config dataclass, declared once in
its package; ``conf/agent/<name>.yaml`` names it as ``/agent_<name>_schema@_here_``, so
``--help`` does not list it as an ``agent=`` option). Blocks that a component reads as a
dataclass of its own (``h2``, ``verdict``, ``order``) use that dataclass as their schema.
"""

import math
from collections.abc import Iterator
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf

from pipeline.agents import registry
from pipeline.agents.limits import check_limits
from pipeline.arena.schema import ArenaSchema, RFSchema, RobotSchema
from pipeline.core.config import known_options
from pipeline.skills.h2.calibration import CalibrationSettings
from pipeline.skills.h2.measures import H2Settings
from pipeline.skills.h2.verdict import Thresholds
from pipeline.skills.tables import TableSettings
from pipeline.transfer.order import OrderSettings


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
class UnitSchema:
    """What the stages of one unit share: an arena, an agent, a seed, an output directory."""

    arena: ArenaSchema = MISSING
    agent: Any = MISSING  # validated by the agent's own schema (agent_<name>_schema)
    robot: RobotSchema = MISSING
    rf: RFSchema = MISSING
    tracking: TrackingSchema = MISSING
    eval: EvalSchema = field(default_factory=EvalSchema)
    seed: int = 0
    out_dir: str = MISSING


@dataclass
class ConfigSchema(UnitSchema):
    """The primary config, ``conf/config.yaml`` (the train stage)."""

    parallel: ParallelSchema = MISSING
    resume: bool = False  # continue from <out_dir>.checkpoint/ (agents that checkpoint)


@dataclass
class SkillSchema:
    """``conf/skill/*.yaml``: a skill predicate."""

    name: str = MISSING
    sensors: Any = "all"  # indices into robot.sensor_angles, or "all"
    threshold: float = MISSING


@dataclass
class SkillStageSchema(UnitSchema):
    """What the skill stages share: a unit and its skill."""

    skill: SkillSchema = MISSING


@dataclass
class RolloutSchema:
    """``rollout`` of ``conf/extract.yaml``."""

    episodes: int = MISSING
    epsilon: float = MISSING


@dataclass
class FigureSchema:
    """``figure`` of ``conf/extract.yaml``."""

    max_dots: int = MISSING


@dataclass
class ExtractSchema(SkillStageSchema):
    """``conf/extract.yaml``."""

    train_dir: str = MISSING
    rollout: RolloutSchema = field(default_factory=RolloutSchema)
    figure: FigureSchema = field(default_factory=FigureSchema)


@dataclass
class RetrainSchema(SkillStageSchema):
    """``conf/retrain.yaml``."""

    rule: str = MISSING
    extract_dir: str = MISSING
    tables: TableSettings = MISSING


@dataclass
class VerifySchema(SkillStageSchema):
    """``conf/verify.yaml``."""

    train_dir: str = MISSING
    extract_dir: str = MISSING
    retrain_dirs: dict[str, str] = field(default_factory=dict)
    reference_train_dir: str | None = None
    reference_seed: int | None = None
    h2: H2Settings = MISSING
    verdict: Thresholds = MISSING
    calibration: CalibrationSettings = MISSING


@dataclass
class StudyStageSchema:
    """``conf/transfer.yaml`` and ``conf/report.yaml``: stages over the whole study."""

    study: Any = MISSING  # conf/study.yaml
    agent: Any = None  # an experiment's agent keys (unused here)
    rf: RFSchema | None = None
    tracking: TrackingSchema = MISSING
    eval: EvalSchema = field(default_factory=EvalSchema)
    artifacts: str = "artifacts"
    extra_targets: list[str] = field(default_factory=list)
    out_dir: str = MISSING


@dataclass
class TransferSchema(StudyStageSchema):
    """``conf/transfer.yaml``: a stage over the study, and the settings of its order."""

    order: OrderSettings = field(default_factory=OrderSettings)


@dataclass
class DesignSchema:
    """``conf/design.yaml``: one candidate layout of the optimal-environment search."""

    family: str = MISSING
    suite: Any = MISSING  # conf/suite/<name>.yaml (pipeline.design.suite.build_suite)
    layout: dict[str, Any] = field(default_factory=dict)  # the family's parameters (numbers)
    layout_seed: int = 0
    copies: int = 64
    agent: Any = MISSING  # validated by the agent's own schema (agent_<name>_schema)
    robot: RobotSchema = MISSING
    rf: RFSchema = MISSING
    parallel: ParallelSchema = MISSING
    tracking: TrackingSchema = MISSING
    eval: EvalSchema = field(default_factory=EvalSchema)
    arena: ArenaSchema | None = None  # set by the job: the candidate layout
    seed: int = 0
    resume: bool = False
    out_dir: str = MISSING
    arena_dir: str | None = None  # None: the sweep directory
    compare: list[str] = field(default_factory=list)


#: The primary-config schema of each stage (``<name>_schema`` in the defaults list).
STAGE_SCHEMAS = {
    "config": ConfigSchema,
    "extract": ExtractSchema,
    "retrain": RetrainSchema,
    "verify": VerifySchema,
    "study_stage": StudyStageSchema,
    "transfer": TransferSchema,
    "design": DesignSchema,
}


def numbers(node: Any, key: str = "") -> Iterator[tuple[str, float]]:
    """Every number of a config (resolved) with its dotted key (``arena.cylinders.0.radius``)."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from numbers(v, f"{key}.{k}" if key else str(k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from numbers(v, f"{key}.{i}")
    elif isinstance(node, int | float) and not isinstance(node, bool):
        yield key, float(node)


def unknown_keys(node: Any, key: str = "") -> Iterator[str]:
    """Dotted keys that no schema declares (Hydra's ``+key=value`` adds them to typed nodes)."""
    if isinstance(node, DictConfig | ListConfig) and (node._is_none() or node._is_missing()):
        return
    if isinstance(node, ListConfig):
        for i, child in enumerate(node._iter_ex(resolve=False)):
            yield from unknown_keys(child, f"{key}.{i}")
    elif isinstance(node, DictConfig):
        schema = OmegaConf.get_type(node)
        known = {f.name for f in fields(schema)} if is_dataclass(schema) else None
        for k, child in node.items_ex(resolve=False):
            dotted = f"{key}.{k}" if key else str(k)
            if known is not None and k not in known:
                yield dotted
            yield from unknown_keys(child, dotted)


#: Lower bounds of the shared keys: ``(key, bound, whether the bound itself is allowed)``.
BOUNDS = (
    ("seed", 0, True),
    ("layout_seed", 0, True),
    ("copies", 1, True),
    ("eval.episodes", 1, True),
    ("eval.trajectories", 1, True),
    ("eval.paired", 1, True),
    ("parallel.workers", 0, True),
    ("parallel.num_cpus", 1, True),
    ("parallel.cpus_per_worker", 0, False),
    ("parallel.ray_threads", 0, True),
    ("parallel.round_ticks", 1, True),
    ("parallel.max_restarts", 0, True),
    ("parallel.round_timeout_s", 0, False),
)


def check_values(cfg: DictConfig) -> None:
    """Refuse values no stage can use, before any work, naming the key.

    Keys no schema declares; mandatory values left unset; NaN or infinity anywhere; the
    :data:`BOUNDS` (a negative ``seed``, evaluation sizes below 1, Ray settings that could
    only fail after Ray started); ``parallel.address`` without workers, which would be
    ignored; the upper bounds of :func:`~pipeline.agents.limits.check_limits` (PyBullet's
    ray batch, a local Ray's CPUs, a week of steps). Ranges of the agents, the arena and the
    RF are checked by their own constructors; the memory a training job needs, by the train
    stage (:func:`~pipeline.agents.limits.train_needs`).
    """
    for key in unknown_keys(cfg):
        raise ValueError(
            f"{key}: no such key (see the stage's conf/*.yaml and pipeline/runtime/schema.py)"
        )
    for key in sorted(OmegaConf.missing_keys(cfg)):
        raise ValueError(f"{key} is missing: set it in its YAML file or with {key}=...")
    for key, value in numbers(OmegaConf.to_container(cfg, resolve=True)):
        if not math.isfinite(value):
            raise ValueError(f"{key} must be a finite number, got {value}")
    for key, bound, inclusive in BOUNDS:
        value = OmegaConf.select(cfg, key)
        if value is not None and (value < bound if inclusive else value <= bound):
            raise ValueError(f"{key} must be {'>=' if inclusive else '>'} {bound}, got {value}")
    parallel = cfg.get("parallel")
    if parallel is not None and parallel.address is not None and parallel.workers == 0:
        raise ValueError(
            f"parallel.address={parallel.address} is set but parallel.workers is 0 (no Ray "
            "workers): add parallel=ray (or parallel.workers=N)"
        )
    check_limits(cfg)


def register() -> None:
    """Store the schemas in Hydra's ConfigStore (idempotent)."""
    cs = ConfigStore.instance()
    for name, node in STAGE_SCHEMAS.items():
        cs.store(name=f"{name}_schema", node=node)
    for name, schema in registry.schemas().items():  # top level: not an option of `agent=`
        cs.store(name=f"agent_{name}_schema", node=schema)
    for name in known_options("arena_family"):  # conf/design.yaml's `family=` options
        cs.store(group="family", name=name, node=design_family(name), package="_global_")


def design_family(name: str) -> dict[str, Any]:
    """The ``family=<name>`` option of ``conf/design.yaml``: the name and the defaults.

    ``layout`` holds every parameter of ``conf/arena_family/<name>.yaml`` at its default,
    so that ``layout.count=9`` overrides one of them (and ``layout.cont=9`` is refused).
    """
    from pipeline.design.family import load_family, param_space

    params = param_space(load_family(name)).values()
    return {"family": name, "layout": {p.name: p.default for p in params}}
