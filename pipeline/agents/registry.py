"""Load the greedy policy of a trained agent from its train stage's ``out_dir``."""

from pathlib import Path
from typing import Any

from pipeline.agents.discretise import Discretiser
from pipeline.agents.evaluate import Policy
from pipeline.agents.tabular import greedy_policy
from pipeline.io import load_npz

#: The artefact each agent's train stage leaves in ``out_dir``.
ARTEFACTS = {"qlearning": "q_table.npz", "dqn": "q_net.pt"}


def load_policy(train_dir: str | Path) -> tuple[Policy, dict[str, Any]]:
    """The greedy policy in ``train_dir`` and the ``meta`` it was trained under.

    ``meta`` has at least ``arena``, ``robot``, ``rf`` and ``agent`` (config mappings).

    Raises:
        FileNotFoundError: if ``train_dir`` holds no trained agent.

    """
    d = Path(train_dir)
    if (d / ARTEFACTS["qlearning"]).is_file():
        meta, arrays = load_npz(d / ARTEFACTS["qlearning"])
        return greedy_policy(arrays["q"], Discretiser.from_dict(meta["discretisation"])), meta
    if (d / ARTEFACTS["dqn"]).is_file():
        from pipeline.agents.dqn import load_dqn  # torch only when needed

        return load_dqn(d)
    raise FileNotFoundError(
        f"no trained agent in {d} (expected one of {', '.join(ARTEFACTS.values())}): "
        "run the train stage first (dvc repro train)"
    )
