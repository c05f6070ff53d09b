"""The study's artefacts as options, checked before any work.

Option ``a`` of a learner seed is the tabular skill learned in arena ``a`` by study seed
:meth:`~pipeline.hierarchy.settings.HierarchySettings.study_seed`: pi_M' of the retrain
stage (rule ``rule``) or pi_M of the train stage, on the discretisation of
``conf/agent/qlearning.yaml``, which the high level shares.
"""

from pathlib import Path
from typing import Any

from pipeline.agents import registry
from pipeline.agents.tabular.config import QLearningConfig
from pipeline.arena.discretise import Discretiser
from pipeline.core import paths
from pipeline.core.config import load_group
from pipeline.hierarchy.options import Option
from pipeline.hierarchy.settings import HierarchySettings
from pipeline.skills.predicate import Skill

#: The agent whose skills are options (tabular: its states are the high level's).
OPTION_AGENT = "qlearning"


def option_model(s: HierarchySettings, arena: str, seed: int, policy: str) -> Path:
    """The model file of the option learned in ``arena`` by study seed ``seed``."""
    agent, root = registry.get(OPTION_AGENT), Path(s.study_dir)
    if policy == "retrain":
        where = paths.retrain_dir(arena, OPTION_AGENT, s.skill, s.rule, seed, root)
    else:
        where = paths.train_dir(arena, OPTION_AGENT, seed, root)
    return where / agent.model_file(policy)


def check_study(s: HierarchySettings, policies: set[str]) -> None:
    """Refuse missing study artefacts (one line naming the first and how to make it).

    ``policies``: ``train`` (pi_M) and / or ``retrain`` (pi_M'), of every skill arena and
    study seed.

    Raises:
        FileNotFoundError: for the first one not there.

    """
    for policy in sorted(policies):
        for seed in sorted(set(s.study_seeds)):
            for arena in s.skill_arenas:
                path = option_model(s, arena, seed, policy)
                if not path.is_file():
                    raise FileNotFoundError(
                        f"study artefact {path} not found: run the study (dvc repro) or set "
                        f"study_dir= to where it wrote its artefacts"
                    )


def agent_config(s: HierarchySettings) -> QLearningConfig:
    """The tabular agent's settings at the hierarchy's budget and curve interval."""
    agent = registry.get(OPTION_AGENT)
    spec = load_group("agent", OPTION_AGENT)
    spec.update(
        total_steps=s.budget,
        select_every_steps=s.eval_every,
        log_every_steps=s.eval_every,
        select_episodes=s.validation,
    )
    return agent.config(spec)


def skill_of(s: HierarchySettings, n_sensors: int) -> Skill:
    """The options' skill."""
    return Skill.from_dict(load_group("skill", s.skill), n_sensors)


def load_options(
    s: HierarchySettings, seed: int, policy: str, disc: Discretiser, n_sensors: int
) -> list[Option]:
    """One option per skill arena, from study seed ``seed`` (checked against ``disc``).

    Raises:
        ValueError: for an artefact of another discretisation, skill or rule.

    """
    agent, skill = registry.get(OPTION_AGENT), skill_of(s, n_sensors)
    options = []
    for arena in s.skill_arenas:
        path = option_model(s, arena, seed, policy)
        q, meta = agent.load(path, policy)
        _check(path, meta, "discretisation", disc.to_dict())
        if policy == "retrain":
            _check(path, meta, "skill", skill.to_dict())
            _check(path, meta, "rule", s.rule)
        options.append(Option(arena, skill, q, s.cap))
    return options


def _check(path: Path, meta: dict[str, Any], key: str, want: Any) -> None:
    if meta.get(key) != want:
        raise ValueError(f"{path} was made with another {key}: {meta.get(key)!r}, not {want!r}")
