"""Stage plumbing shared by extract, retrain and verify: config -> parts, checked inputs.

Every input artefact (``q_table.npz`` of train, ``skill_rf.npz`` of extract, ``q_skill.npz``
of retrain) carries a ``meta`` record of the arena, robot, RF, discretisation and agent it
belongs to. :func:`load_checked` compares it with the configured ones and refuses a
mismatch with one line naming the key, before any long work starts.
"""

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from pipeline.agents.discretise import Discretiser
from pipeline.agents.tabular import QLearningConfig
from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.arena.robot import RobotSpec
from pipeline.config import container
from pipeline.io import load_npz
from pipeline.skills.predicate import Skill, skill_states

#: Arena keys that do not change the arena (how many copies run side by side).
_NOT_LAYOUT = ("copies",)


@dataclass(frozen=True, eq=False)
class Parts:
    """What a skill stage is configured with, validated (no simulator built yet)."""

    agent: QLearningConfig
    disc: Discretiser
    skill: Skill
    skill_mask: np.ndarray
    n_actions: int

    def meta(self, cfg: DictConfig, **extra: Any) -> dict[str, Any]:
        """The ``meta`` record of an artefact written under ``cfg``."""
        return {
            "arena": container(cfg.arena),
            "robot": container(cfg.robot),
            "rf": container(cfg.rf),
            "discretisation": self.disc.to_dict(),
            "agent": container(cfg.agent),
            "skill": self.skill.to_dict(),
            "seed": int(cfg.seed),
            **extra,
        }


def parts(cfg: DictConfig) -> Parts:
    """Validate the agent, discretisation and skill of ``cfg`` (fails fast, no PyBullet)."""
    if cfg.agent.name != "qlearning":
        raise ValueError(f"agent {cfg.agent.name!r} is not supported by the skill stages")
    agent = QLearningConfig.from_dict(cfg.agent)
    robot = RobotSpec.from_dict(container(cfg.robot))
    disc = Discretiser.from_agent(cfg.agent, robot.n_sensors)
    skill = Skill.from_dict(container(cfg.skill), robot.n_sensors)
    return Parts(agent, disc, skill, skill_states(skill, disc), robot.n_actions)


def arena_batch(cfg: DictConfig) -> ArenaBatch:
    """The configured arena batch (K = ``arena.copies``)."""
    return make_arena_batch(container(cfg.arena), robot=container(cfg.robot), rf=container(cfg.rf))


def _comparable(meta: Mapping[str, Any], with_skill: bool) -> dict[str, Any]:
    arena = {k: v for k, v in dict(meta["arena"]).items() if k not in _NOT_LAYOUT}
    view = {
        "arena": arena,
        "robot": meta["robot"],
        "rf": meta["rf"],
        "discretisation": meta["discretisation"],
        "gamma": float(meta["agent"]["gamma"]),
    }
    if with_skill:
        view["skill"] = meta["skill"]
    return view


def check_meta(meta: Mapping[str, Any], expected: Mapping[str, Any], path: Path) -> None:
    """Refuse an artefact whose ``meta`` does not match ``expected`` (one-line ValueError).

    Both are full meta records (:meth:`Parts.meta`); the arena (without ``copies``), robot,
    universal RF, discretisation, ``gamma`` and (when ``expected`` has one) skill must match.
    """
    with_skill = "skill" in expected
    try:
        got = _comparable(meta, with_skill)
    except KeyError as e:
        raise ValueError(f"{path}: not a skill-pipeline artefact (meta has no {e})") from None
    want = _comparable(expected, with_skill)
    for key, value in want.items():
        if got[key] == value:
            continue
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


def load_q(
    path: str | Path, expected: Mapping[str, Any], n_states: int, n_actions: int
) -> tuple[dict[str, Any], np.ndarray]:
    """Load and check a Q-table artefact: ``(meta, q)``, ``q`` of shape ``[n_states, n_actions]``.

    Pass ``expected`` through :func:`without_skill` for a train Q-table (it has no skill).
    """
    meta, data = load_checked(path, expected, ("q",))
    q = data["q"]
    if q.shape != (n_states, n_actions) or not np.all(np.isfinite(q)):
        raise ValueError(f"{path}: q has shape {q.shape}, expected ({n_states}, {n_actions})")
    return meta, q


def without_skill(meta: Mapping[str, Any]) -> dict[str, Any]:
    """``meta`` without its skill (what a train Q-table is checked against)."""
    return {k: v for k, v in meta.items() if k != "skill"}
