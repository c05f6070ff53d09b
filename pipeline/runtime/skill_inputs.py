"""The skill stages' (extract, retrain, verify) setup and checked inputs, from the config.

Every input artefact (the train stage's model, ``skill_rf.npz`` and ``experience.npz`` of
extract, the retrain stage's model) carries a ``meta`` record of the arena, robot, RF,
discretisation (agents with discrete states), agent, seed and skill it belongs to.
:func:`check_meta` compares it with the configured ones and refuses a mismatch with one
line naming the key, before any long work starts. Which agent made a model is the
registry's business (:mod:`pipeline.agents.registry`); nothing here asks.
"""

from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from pipeline.agents import registry
from pipeline.agents.base import Agent, QFunction
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.arena.robot import RobotSpec
from pipeline.core.config import container, load_group
from pipeline.core.io import load_npz
from pipeline.mdp.rules import PAPER, RULE_NAMES, ExitRule, exit_rule
from pipeline.skills.experience import Experience
from pipeline.skills.h2.unit import UnitPolicies
from pipeline.skills.kept import kept_arrays, thaw
from pipeline.skills.predicate import Skill, skill_states
from pipeline.skills.rf import ExitRF, exit_rf
from pipeline.skills.tables import (
    TABLE_RULES,
    TableExits,
    TableSettings,
    from_arrays,
    table_exits,
)

#: Arena keys that do not change the arena (how many copies run side by side).
_NOT_LAYOUT = ("copies",)
#: What must agree between an artefact and the configuration it is used under.
_MATCHED = ("arena", "robot", "rf", "agent", "discretisation", "gamma", "seed")


@dataclass(frozen=True, eq=False)
class SkillSetup:
    """What a skill stage is configured with, validated (no simulator built yet).

    ``states`` is the agent's discretisation (None for agents on raw observations).
    """

    agent: Agent
    config: Any
    states: Discretiser | None
    skill: Skill
    n_actions: int
    n_sensors: int

    def meta(self, cfg: DictConfig, **extra: Any) -> dict[str, Any]:
        """The ``meta`` record of an artefact written under ``cfg``."""
        return {
            "arena": container(cfg.arena),
            "robot": container(cfg.robot),
            "rf": container(cfg.rf),
            **self.agent.meta(self.config, self.n_sensors),
            "agent": container(cfg.agent),
            "skill": self.skill.to_dict(),
            "seed": int(cfg.seed),
            **extra,
        }


def skill_setup(cfg: DictConfig) -> SkillSetup:
    """Validate the agent, its states and the skill of ``cfg`` (fails fast, no PyBullet)."""
    robot = RobotSpec.from_dict(container(cfg.robot))
    skill = Skill.from_dict(container(cfg.skill), robot.n_sensors)
    agent = registry.get(str(cfg.agent.name))
    config = agent.config(cfg.agent)
    states = agent.states(config, robot.n_sensors)
    if states is not None:
        skill_states(skill, states)  # a skill the discretisation cannot express: refused
    return SkillSetup(agent, config, states, skill, robot.n_actions, robot.n_sensors)


def arena_batch(cfg: DictConfig, num_threads: int = 0) -> ArenaBatch:
    """The configured arena batch (K = ``arena.copies``)."""
    return make_arena_batch(
        container(cfg.arena),
        robot=container(cfg.robot),
        rf=container(cfg.rf),
        num_threads=num_threads,
    )


def _comparable(meta: Mapping[str, Any], with_skill: bool) -> dict[str, Any]:
    arena = {k: v for k, v in dict(meta["arena"]).items() if k not in _NOT_LAYOUT}
    view = {
        "arena": arena,
        "robot": meta["robot"],
        "rf": meta["rf"],
        "agent": meta["agent"]["name"],
        "discretisation": meta.get("discretisation"),
        "gamma": float(meta["agent"]["gamma"]),
        "seed": meta.get("seed"),
    }
    if with_skill:
        view["skill"] = meta["skill"]
    return view


def check_meta(meta: Mapping[str, Any], expected: Mapping[str, Any], path: Path) -> None:
    """Refuse an artefact whose ``meta`` does not match ``expected`` (one-line ValueError).

    Both are full meta records (:meth:`SkillSetup.meta`); the arena (without ``copies``), robot,
    universal RF, discretisation, agent, ``gamma``, seed and (when ``expected`` has one)
    skill must match.
    """
    with_skill = "skill" in expected
    try:
        got = _comparable(meta, with_skill)
    except KeyError as e:
        raise ValueError(f"{path}: not a skill-pipeline artefact (meta has no {e})") from None
    want = _comparable(expected, with_skill)
    for key in (*_MATCHED, *(["skill"] if with_skill else [])):
        if got[key] == want[key]:
            continue
        value = want[key]
        if key == "arena" and got[key].get("name") != value.get("name"):
            raise ValueError(
                f"{path} belongs to arena {got[key].get('name')!r}, "
                f"but arena={value.get('name')} is configured"
            )
        differ = (
            sorted(k for k in set(got[key]) | set(value) if got[key].get(k) != value.get(k))
            if isinstance(value, dict) and isinstance(got[key], dict)
            else []
        )
        detail = f" (differs in {', '.join(differ)})" if differ else ""
        raise ValueError(
            f"{path} was made with another {key}{detail}: {got[key]!r} there, {value!r} configured"
        )


def load_checked(
    path: str | Path, expected: Mapping[str, Any], arrays: tuple[str, ...]
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Load an ``.npz`` artefact, check its ``meta`` and that it holds ``arrays``.

    Raises:
        FileNotFoundError: if the file is missing (naming it).
        ValueError: on a mismatched meta or a missing array.

    """
    path = Path(path)
    meta, data = load_npz(path)
    check_meta(meta, expected, path)
    missing = [name for name in arrays if name not in data]
    if missing:
        raise ValueError(f"{path} lacks the array(s) {', '.join(missing)}: rerun its stage")
    return meta, data


def without_skill(meta: Mapping[str, Any]) -> dict[str, Any]:
    """``meta`` without its skill (what a train model is checked against)."""
    return {k: v for k, v in meta.items() if k != "skill"}


def load_model(
    p: SkillSetup, directory: str | Path, stage: str, expected: Mapping[str, Any]
) -> tuple[QFunction, dict[str, Any]]:
    """The model that ``stage`` (train or retrain) wrote into ``directory``, checked.

    Raises:
        FileNotFoundError: naming the file and the stage to run.
        ValueError: if its meta does not match ``expected``.

    """
    q, meta = registry.load_model(p.agent, directory, stage)
    check_meta(meta, expected, Path(directory) / p.agent.model_file(stage))
    return q, meta


def load_pi_m(
    p: SkillSetup, cfg: DictConfig, directory: str | Path, seed: int | None = None
) -> QFunction:
    """pi_M of the train stage in ``directory``, checked against the config.

    ``seed``: the training seed it must have (default: ``cfg.seed``; the noise floor is
    pi_M of another seed).
    """
    expected = without_skill(p.meta(cfg))
    if seed is not None:
        expected["seed"] = seed
    return load_model(p, directory, "train", expected)[0]


def load_pi_skill(p: SkillSetup, cfg: DictConfig, rule: str, directory: str | Path) -> QFunction:
    """pi_M' of ``rule`` from a retrain stage's ``directory``, checked to be of that rule."""
    q, meta = load_model(p, directory, "retrain", p.meta(cfg))
    if meta.get("rule") != rule:
        path = Path(directory) / p.agent.model_file("retrain")
        raise ValueError(f"{path} was retrained with rule {meta.get('rule')!r}, listed as {rule!r}")
    return q


def load_skill_rf(
    p: SkillSetup, extract_dir: str | Path, expected: Mapping[str, Any]
) -> tuple[QFunction, ExitRF, np.ndarray]:
    """pi_M and R' as the extract stage kept them, and the start poses of M'."""
    path = Path(extract_dir) / "skill_rf.npz"
    meta, data = load_checked(path, expected, ("starts", *kept_arrays(p.states)))
    q, exits, own_meta = thaw(p.agent, path, data, meta, p.skill, p.states, p.n_actions)
    if own_meta is not None:
        check_meta(own_meta, expected, path.parent / p.agent.model_file("extract"))
    return q, exits, data["starts"]


def load_experience(p: SkillSetup, cfg: DictConfig) -> Experience:
    """pi_M's experience as the extract stage kept it (``extract_dir/experience.npz``)."""
    path = Path(cfg.extract_dir) / "experience.npz"
    _, data = load_checked(path, p.meta(cfg), tuple(f.name for f in fields(Experience)))
    return Experience.from_arrays(data)


def table_cells(p: SkillSetup, cells_agent: str) -> Discretiser:
    """The discretisation of the exit tables: the agent's own, else ``cells_agent``'s."""
    if p.states is not None:
        return p.states
    other = registry.get(cells_agent)
    states = other.states(other.config(load_group("agent", cells_agent)), p.n_sensors)
    if states is None:
        raise ValueError(f"tables.cells={cells_agent} has no discretisation: name a tabular agent")
    return states


def rule_exits(
    cfg: DictConfig, p: SkillSetup, batch: ArenaBatch, pi_m: QFunction, learned: ExitRF
) -> tuple[ExitRF, ExitRule, TableExits | None]:
    """What M' pays for ``cfg.rule``: the learned R' and its rule, or a table rule's R'.

    A table rule's R' is measured here in ``batch`` (:func:`~pipeline.skills.tables.table_exits`,
    settings ``cfg.tables``) and paid as ``paper`` pays; it is also returned as the table
    to keep (else None).
    """
    rule = str(cfg.rule)
    if rule not in TABLE_RULES:
        return learned, exit_rule(rule), None
    settings = TableSettings(**container(cfg.tables))
    cells = table_cells(p, settings.cells)
    table = table_exits(
        rule, batch, pi_m.act, learned, cells, p.config.gamma, settings,
        lambda: load_experience(p, cfg),
    )  # fmt: skip
    return table, PAPER, table


def check_rule(rule: str) -> None:
    """Refuse a rule that is neither a learned one nor a table rule (one line)."""
    if rule not in TABLE_RULES:
        exit_rule(rule)


def load_unit(p: SkillSetup, cfg: DictConfig) -> UnitPolicies:
    """pi_M, its experience, pi_M' (and a table rule's R') per rule, the reference pi_M."""
    pi_m = load_pi_m(p, cfg, cfg.train_dir)
    exp = load_experience(p, cfg)
    rules = list(cfg.retrain_dirs)
    if not rules:
        known = (*RULE_NAMES, *TABLE_RULES)
        raise ValueError(f"retrain_dirs must map rules of {known} to directories, got {rules}")
    for rule in rules:
        check_rule(rule)  # an unknown rule: refused here
    pi_skill = {rule: load_pi_skill(p, cfg, rule, cfg.retrain_dirs[rule]) for rule in rules}
    tables = {
        rule: load_table(p, cfg, pi_m, cfg.retrain_dirs[rule])
        for rule in rules
        if rule in TABLE_RULES
    }
    return UnitPolicies(pi_m, exp, pi_skill, load_floor(p, cfg), tables)


def load_table(p: SkillSetup, cfg: DictConfig, pi_m: QFunction, directory: str | Path) -> ExitRF:
    """The R' a table rule's retrain stage measured (``exit_table.npz``), checked."""
    path = Path(directory) / "exit_table.npz"
    meta, data = load_checked(path, p.meta(cfg), ("mean", "count", "fill"))
    cells = Discretiser.from_dict(meta["cells"])
    return from_arrays(exit_rf(pi_m, p.skill, p.states, p.n_actions), cells, data)


def load_floor(p: SkillSetup, cfg: DictConfig) -> QFunction | None:
    """pi_M of another training seed (``reference_train_dir``, ``reference_seed``), or None."""
    if not cfg.get("reference_train_dir"):
        return None
    seed = cfg.get("reference_seed")
    if seed is None or int(seed) == int(cfg.seed):
        raise ValueError(
            "reference_train_dir needs reference_seed, the training seed of that pi_M "
            f"(another one than seed={cfg.seed})"
        )
    return load_pi_m(p, cfg, cfg.reference_train_dir, seed=int(seed))
