"""Where each stage of the study writes: one place for the artefact paths.

``dvc.yaml`` runs one stage per group of units (:func:`train_group`: an arena; the skill
stages' groups: an arena, agent and skill). Its units, every agent and seed of
``conf/study.yaml`` (and for retrain both exit rules), run as the jobs of one Hydra
multirun, each into its own directory inside the group's, which is the stage's DVC ``out``.
``dvc.yaml`` and the stage configs' input defaults (``train_dir``, ``extract_dir``, ...)
name the same directories; a stage's own default ``out_dir`` is the same path under
:data:`RUNS` instead. ``tests/test_study.py`` checks that they agree with these functions.
"""

from pathlib import Path

#: Root of every stage's output in the study (DVC ``outs``; ``dvc.yaml`` passes the paths).
ARTIFACTS = Path("artifacts")
#: Root of a stage's default ``out_dir`` outside the study (``${urf.out_dir:...}``).
RUNS = Path("runs")


def train_group(arena: str, root: Path = ARTIFACTS) -> Path:
    """The train stage's DVC ``out`` for ``arena``: every agent and seed trained in it."""
    return root / "train" / arena


def train_dir(arena: str, agent: str, seed: int, root: Path = ARTIFACTS) -> Path:
    """One train job's ``out_dir``: the policy of ``agent`` trained in ``arena``."""
    return train_group(arena, root) / f"{agent}-seed{seed}"


def skill_group(stage: str, arena: str, agent: str, skill: str, root: Path = ARTIFACTS) -> Path:
    """A skill stage's (extract, retrain, verify) DVC ``out``: every seed of one case."""
    return root / stage / f"{arena}-{agent}-{skill}"


def extract_dir(arena: str, agent: str, skill: str, seed: int, root: Path = ARTIFACTS) -> Path:
    """One extract job's ``out_dir``: the skill RF of one trained policy."""
    return skill_group("extract", arena, agent, skill, root) / f"seed{seed}"


def retrain_dir(
    arena: str, agent: str, skill: str, rule: str, seed: int, root: Path = ARTIFACTS
) -> Path:
    """One retrain job's ``out_dir``: pi_M' learned on M' paid by ``rule``."""
    return skill_group("retrain", arena, agent, skill, root) / f"{rule}-seed{seed}"


def verify_dir(arena: str, agent: str, skill: str, seed: int, root: Path = ARTIFACTS) -> Path:
    """One verify job's ``out_dir``: pi_M' against pi_M on the skill, every rule."""
    return skill_group("verify", arena, agent, skill, root) / f"seed{seed}"


def transfer_dir(root: Path = ARTIFACTS) -> Path:
    """The transfer stage's ``out_dir``: every policy of the study in every arena."""
    return root / "transfer"
