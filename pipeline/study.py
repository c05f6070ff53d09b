"""Where each stage of the study writes: one place for the artefact paths.

``dvc.yaml`` and the stage configs' input defaults (``train_dir``, ``extract_dir``, ...)
name the same directories; a stage's own default ``out_dir`` is the same path under
:data:`RUNS` instead. ``tests/test_study.py`` checks that they agree with these functions.
"""

from pathlib import Path

#: Root of every stage's output in the study (DVC ``outs``; ``dvc.yaml`` passes the paths).
ARTIFACTS = Path("artifacts")
#: Root of a stage's default ``out_dir`` outside the study (``${urf.out_dir:...}``).
RUNS = Path("runs")


def train_dir(arena: str, agent: str, seed: int, root: Path = ARTIFACTS) -> Path:
    """The train stage's ``out_dir``: the policy of ``agent`` trained in ``arena``."""
    return root / "train" / f"{arena}-{agent}-seed{seed}"


def extract_dir(arena: str, agent: str, skill: str, seed: int, root: Path = ARTIFACTS) -> Path:
    """The extract stage's ``out_dir``: the skill RF of one trained policy."""
    return root / "extract" / f"{arena}-{agent}-{skill}-seed{seed}"


def retrain_dir(
    arena: str, agent: str, skill: str, rule: str, seed: int, root: Path = ARTIFACTS
) -> Path:
    """The retrain stage's ``out_dir``: pi_M' learned on M' paid by ``rule``."""
    return root / "retrain" / f"{arena}-{agent}-{skill}-{rule}-seed{seed}"


def verify_dir(arena: str, agent: str, skill: str, seed: int, root: Path = ARTIFACTS) -> Path:
    """The verify stage's ``out_dir``: pi_M' against pi_M on the skill, every rule."""
    return root / "verify" / f"{arena}-{agent}-{skill}-seed{seed}"


def transfer_dir(root: Path = ARTIFACTS) -> Path:
    """The transfer stage's ``out_dir``: every policy of the study in every arena."""
    return root / "transfer"
