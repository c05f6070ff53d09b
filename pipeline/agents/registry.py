"""The agents, by ``cfg.agent.name``: ``get("qlearning")``, ``register(agent)``.

Built-in agents are imported when first asked for, so a tabular stage never imports
torch. Their config schemas (:func:`schemas`) import nothing heavy.
"""

import importlib
from pathlib import Path
from typing import Any

from pipeline.agents.base import Agent, QFunction

#: Built-in agents: name -> (plugin module with ``AGENT``, "module:Class" of its schema).
BUILT_IN = {
    "qlearning": (
        "pipeline.agents.tabular.plugin",
        "pipeline.agents.tabular.config:QLearningConfig",
    ),
    "dqn": ("pipeline.agents.dqn.plugin", "pipeline.agents.dqn.config:DQNConfig"),
}
_agents: dict[str, Agent] = {}


def register(agent: Agent) -> None:
    """Make ``agent`` available as ``agent=<agent.name>`` (a later one replaces it)."""
    _agents[agent.name] = agent


def names() -> list[str]:
    """Every known agent name."""
    return sorted(set(BUILT_IN) | set(_agents))


def get(name: str) -> Agent:
    """The agent called ``name``.

    Raises:
        ValueError: for an unknown name, listing the known ones.

    """
    if name not in _agents:
        if name not in BUILT_IN:
            raise ValueError(f"agent {name!r} is unknown; known: {', '.join(names())}")
        register(importlib.import_module(BUILT_IN[name][0]).AGENT)
    return _agents[name]


def load_model(
    agent: Agent, directory: str | Path, stage: str = "train"
) -> tuple[QFunction, dict[str, Any]]:
    """The model that ``stage`` (train or retrain) of ``agent`` wrote into ``directory``.

    Raises:
        FileNotFoundError: naming the file and the stage to run.

    """
    path = Path(directory) / agent.model_file(stage)
    if not path.is_file():
        raise FileNotFoundError(
            f"artefact {path} not found: run the {stage} stage with agent={agent.name} first"
        )
    return agent.load(path, stage)


def schemas() -> dict[str, Any]:
    """Name -> config dataclass of the built-in agents (for Hydra's ConfigStore)."""
    out = {}
    for name, (_, where) in BUILT_IN.items():
        module, _, cls = where.partition(":")
        out[name] = getattr(importlib.import_module(module), cls)
    return out
