"""R' as the extract stage keeps it for the retrain stage, for any agent.

* An agent with discrete states: arrays of ``skill_rf.npz``: ``skill`` (the tabular
  ``S_skill``), ``q_exit`` (eq. 3's ``Q_M(s, a)`` on skill rows), ``v`` (the ``V_M`` that
  ``exit_value`` pays as ``r + gamma * V_M(s')``), and ``exit_value``, ``exit_count``: its
  per-``(s, a)`` mean and count over the observed exits.
* An agent on raw observations: R' is pi_M itself, saved by the agent beside
  ``skill_rf.npz`` as its ``extract`` model file (the DQN: a ``q_net.pt``).
"""

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.agents.base import Agent, QFunction, TableQ
from pipeline.arena.discretise import Discretiser
from pipeline.mdp.rules import EXIT_VALUE
from pipeline.skills.experience import Experience
from pipeline.skills.predicate import Skill, skill_states
from pipeline.skills.rf import ExitRF, ObsExits, SkillRF, TabularExits

#: The arrays of ``skill_rf.npz`` that hold a tabular R'.
TABLE_ARRAYS = ("skill", "q_exit", "v")


def kept_arrays(states: Discretiser | None) -> tuple[str, ...]:
    """The arrays of ``skill_rf.npz`` (besides ``starts``) that :func:`thaw` reads."""
    return TABLE_ARRAYS if states is not None else ()


def freeze(
    agent: Agent,
    q: QFunction,
    rf: ExitRF,
    exits: Experience,
    out_dir: Path,
    meta: Mapping[str, Any],
) -> dict[str, np.ndarray]:
    """Keep R' (``rf``, built from pi_M ``q``): the arrays for ``skill_rf.npz``.

    An agent on raw observations writes pi_M into ``out_dir`` instead (no arrays).
    """
    if not isinstance(rf, TabularExits):
        agent.save(q, out_dir / agent.model_file("extract"), meta)
        return {}
    table = rf.rf
    mean, count = table.exit_table(
        EXIT_VALUE, exits.s, exits.a, exits.r, exits.s_next, exits.terminated
    )
    return {
        "skill": table.skill,
        "q_exit": table.q_exit,
        "v": table.v,
        "exit_value": mean,
        "exit_count": count,
    }


def thaw(
    agent: Agent,
    path: Path,
    arrays: Mapping[str, np.ndarray],
    meta: Mapping[str, Any],
    skill: Skill,
    states: Discretiser | None,
    n_actions: int,
) -> tuple[QFunction, ExitRF, dict[str, Any] | None]:
    """pi_M and R' as :func:`freeze` kept them, and the meta of any model file it read.

    ``path`` is ``skill_rf.npz``, read as ``arrays`` and ``meta``; the caller checks the
    returned meta.

    Raises:
        FileNotFoundError: if the kept pi_M of an agent on raw observations is missing.
        ValueError: if the kept skill states differ from those of ``skill``.

    """
    if states is not None:
        disc = Discretiser.from_dict(meta["discretisation"])  # checked to equal ``states``
        kept = arrays["skill"].astype(bool)
        if not np.array_equal(kept, skill_states(skill, disc)):
            raise ValueError(f"{path}: its skill states differ from those of the configured skill")
        rf = SkillRF(kept, arrays["q_exit"], arrays["v"], float(meta["agent"]["gamma"]))
        return TableQ(rf.q_exit, disc, rf.gamma), TabularExits(rf, disc), None
    model = path.parent / agent.model_file("extract")
    if not model.is_file():
        raise FileNotFoundError(
            f"artefact {model} not found: run the extract stage with agent={agent.name} first"
        )
    q, own_meta = agent.load(model, "extract")
    return q, ObsExits(skill, q, n_actions), own_meta
