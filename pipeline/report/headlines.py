"""Each stage run's headline: one line of its result, the MLflow run's description.

The runs table of the MLflow UI shows a run's description (``mlflow.note.content``), so a
user sees what a run found without adding metric columns by hand. Each function reads the
flat metrics that the stage wrote (its ``metrics.json``, ``verify.json`` or
``summary.json``).
"""

from collections.abc import Callable, Mapping
from typing import Any

from pipeline.mdp.rules import RULE_NAMES

Metrics = Mapping[str, Any]


def train(m: Metrics) -> str:
    """``success 0.970 in 108.5 steps (200 greedy episodes)``."""
    return (
        f"success {m['eval/success_rate']:.3f} in {m['eval/mean_steps']:.1f} steps "
        f"({m['eval/episodes']:.0f} greedy episodes)"
    )


def extract(m: Metrics) -> str:
    """How many exits R' was read off, and how often pi_M is in the skill."""
    return (
        f"{m['skill/exits']:.0f} exits observed; pi_M in the skill on "
        f"{m['skill/visit_fraction']:.1%} of its steps"
    )


def retrain(m: Metrics) -> str:
    """pi_M''s greedy return in M' against pi_M's there."""
    return (
        f"greedy return in M' {m['retrain/mean_return']:.2f} "
        f"(pi_M there {m['retrain/pi_m_mean_return']:.2f})"
    )


def verify(m: Metrics) -> str:
    """Per rule: the one-step agreement a1 and the paired change in success."""
    parts = [
        f"{rule}: a1 {m[f'skill/{rule}/a1']:.3f}, d_success {m[f'skill/{rule}/d_success']:+.3f}"
        for rule in RULE_NAMES
        if f"skill/{rule}/a1" in m
    ]
    return "; ".join(parts)


def transfer(m: Metrics) -> str:
    """How many (policy, arena) cells the matrix has."""
    return f"{len(m)} cells: success of every policy in every arena"


def report(m: Metrics) -> str:
    """The Hypothesis 2 verdict of every agent x rule."""
    verdicts = [
        f"{key.removeprefix('h2/').removesuffix('/verdict')} {value.upper()}"
        for key, value in sorted(m.items())
        if key.startswith("h2/") and key.endswith("/verdict") and key.count("/") == 3
    ]
    return "H2: " + ", ".join(verdicts) if verdicts else "the study's report"


HEADLINES: dict[str, Callable[[Metrics], str]] = {
    "train": train,
    "extract": extract,
    "retrain": retrain,
    "verify": verify,
    "transfer": transfer,
    "report": report,
}


def headline(stage: str, metrics: Metrics) -> str | None:
    """The headline of a stage's run, or None (an unknown stage, or metrics it lacks)."""
    make = HEADLINES.get(stage)
    try:
        return make(metrics) if make else None
    except (KeyError, TypeError, ValueError):
        return None
