"""Stage plumbing shared by extract, retrain and verify: config -> parts, checked inputs.

Every input artefact (``q_table.npz`` / ``q_net.pt`` of train, ``skill_rf.npz`` (+ the
frozen ``q_net.pt`` of a DQN) of extract, ``q_skill.npz`` / ``q_net.pt`` of retrain) carries
a ``meta`` record of the arena, robot, RF, discretisation (tabular only) and agent it
belongs to. :func:`check_meta` compares it with the configured ones and refuses a mismatch
with one line naming the key, before any long work starts.

Both agents are served: ``agent=qlearning`` (Q-tables over the discretisation, ``S_skill``
a set of states) and ``agent=dqn`` (Q-networks over raw observations, ``S_skill`` the
predicate itself). :func:`load_pi_m` and :func:`load_pi_skill` hide which one it is.
"""

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from pipeline.agents.discretise import Discretiser
from pipeline.agents.evaluate import Policy
from pipeline.agents.tabular import QLearningConfig, greedy_policy
from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.arena.robot import RobotSpec
from pipeline.config import container
from pipeline.io import load_npz
from pipeline.skills.predicate import Skill, skill_states
from pipeline.skills.rf import ExitRF, SkillRF, TabularExits

#: Arena keys that do not change the arena (how many copies run side by side).
_NOT_LAYOUT = ("copies",)


@dataclass(frozen=True, eq=False)
class Parts:
    """What a skill stage is configured with, validated (no simulator built yet).

    ``disc`` and ``skill_mask`` (the tabular ``S_skill``) are None for a DQN.
    """

    agent: Any  # QLearningConfig or DQNConfig
    disc: Discretiser | None
    skill: Skill
    skill_mask: np.ndarray | None
    n_actions: int

    @property
    def neural(self) -> bool:
        """Whether the agent is a DQN (no discretisation)."""
        return self.disc is None

    def meta(self, cfg: DictConfig, **extra: Any) -> dict[str, Any]:
        """The ``meta`` record of an artefact written under ``cfg``."""
        tabular = {} if self.disc is None else {"discretisation": self.disc.to_dict()}
        return {
            "arena": container(cfg.arena),
            "robot": container(cfg.robot),
            "rf": container(cfg.rf),
            **tabular,
            "agent": container(cfg.agent),
            "skill": self.skill.to_dict(),
            "seed": int(cfg.seed),
            **extra,
        }


def parts(cfg: DictConfig) -> Parts:
    """Validate the agent, discretisation and skill of ``cfg`` (fails fast, no PyBullet)."""
    robot = RobotSpec.from_dict(container(cfg.robot))
    skill = Skill.from_dict(container(cfg.skill), robot.n_sensors)
    if cfg.agent.name == "dqn":
        from pipeline.agents.dqn import DQNConfig  # torch only when needed

        return Parts(DQNConfig.from_dict(cfg.agent), None, skill, None, robot.n_actions)
    if cfg.agent.name != "qlearning":
        raise ValueError(f"agent {cfg.agent.name!r} is unknown; use agent=qlearning or agent=dqn")
    agent = QLearningConfig.from_dict(cfg.agent)
    disc = Discretiser.from_agent(cfg.agent, robot.n_sensors)
    return Parts(agent, disc, skill, skill_states(skill, disc), robot.n_actions)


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


@dataclass(frozen=True, eq=False)
class PolicyM:
    """A policy of M as the skill stages use it: greedy actions and the R' it defines.

    Attributes:
        greedy: Raw observations (n, 11) -> greedy actions (n,).
        exits: R' of the configured skill built from its Q-values (tabular or network).
        q: The Q-table (tabular pi_M), None for a DQN.

    """

    greedy: Policy
    exits: ExitRF
    q: np.ndarray | None = None


def tabular_pi_m(q: np.ndarray, p: Parts, rf: SkillRF | None = None) -> PolicyM:
    """A Q-table's policy, with R' ``rf`` (default: built from ``q`` for the skill)."""
    rf = rf if rf is not None else SkillRF.from_q(q, p.skill_mask, p.agent.gamma)
    return PolicyM(greedy_policy(q, p.disc), TabularExits(rf, p.disc), q)


def load_net(
    directory: str | Path, expected: Mapping[str, Any], p: Parts, stage: str
) -> tuple[Any, dict]:
    """The ``q_net.pt`` that ``stage`` wrote into ``directory`` and its meta, checked.

    Raises:
        FileNotFoundError: naming the file and the stage to run (``agent=dqn``).
        ValueError: if its meta does not match ``expected`` or the robot's actions.

    """
    from pipeline.agents.dqn import Q_NET, load_q_net

    path = Path(directory) / Q_NET
    if not path.is_file():
        raise FileNotFoundError(
            f"artefact {path} not found: run the {stage} stage with agent=dqn first"
        )
    net, meta = load_q_net(directory)
    check_meta(meta, expected, path)
    if int(meta["n_actions"]) != p.n_actions:
        raise ValueError(f"{path}: the network has {meta['n_actions']} actions, not {p.n_actions}")
    return net, meta


def net_pi_m(net: Any, meta: Mapping[str, Any], p: Parts) -> PolicyM:
    """A Q-network's policy and R' (:class:`~pipeline.skills.neural.NetSkillRF`)."""
    from pipeline.agents.dqn import DQNConfig, net_policy
    from pipeline.arena.torchrl_env import ObsTransform
    from pipeline.skills.neural import NetSkillRF

    transform = ObsTransform.from_dict(meta["obs_transform"])
    trained = DQNConfig.from_dict(meta["agent"])
    rf = NetSkillRF(p.skill, net, transform, trained.gamma, trained.loss_reward_scale)
    return PolicyM(net_policy(net, transform), rf)


def load_pi_m(p: Parts, cfg: DictConfig, directory: str | Path) -> PolicyM:
    """pi_M of the train stage in ``directory`` (``q_table.npz`` or ``q_net.pt``), checked."""
    expected = without_skill(p.meta(cfg))
    if p.neural:
        return net_pi_m(*load_net(directory, expected, p, "train"), p)
    _, q = load_q(Path(directory) / "q_table.npz", expected, p.disc.n_states, p.n_actions)
    return tabular_pi_m(q, p)


def load_pi_skill(p: Parts, cfg: DictConfig, rule: str, directory: str | Path) -> PolicyM:
    """pi_M' of ``rule`` from a retrain stage's ``directory``, checked to be of that rule."""
    expected = p.meta(cfg)
    if p.neural:
        from pipeline.agents.dqn import Q_NET

        net, meta = load_net(directory, expected, p, "retrain")
        path = Path(directory) / Q_NET
        policy = net_pi_m(net, meta, p)
    else:
        path = Path(directory) / "q_skill.npz"
        meta, q = load_q(path, expected, p.disc.n_states, p.n_actions)
        policy = tabular_pi_m(q, p)
    if meta.get("rule") != rule:
        raise ValueError(f"{path} was retrained with rule {meta.get('rule')!r}, listed as {rule!r}")
    return policy
