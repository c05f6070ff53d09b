"""The hierarchy's measures from finished runs: curves, the table, ``summary.json`` keys.

Per learner and seed: the curve (greedy success on the seed's validation starts every
``eval_every`` steps), steps to ``threshold`` and AUC (:mod:`.measures`), the final success
on the default layout's evaluation starts and on the held-out suite. Each is a mean over
seeds with a seed-bootstrap CI; the speed-up is mean flat steps / mean option steps to
the threshold, seeds paired (:func:`~pipeline.core.stats.seed_bootstrap`).
"""

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.core.io import load_json
from pipeline.core.stats import seed_bootstrap
from pipeline.hierarchy.measures import auc, ratio_of_means, steps_to
from pipeline.hierarchy.runs import ZERO_SHOT
from pipeline.hierarchy.settings import LEARNERS, HierarchySettings

#: The curve column of each kind of run.
_CURVE = {
    "options": ("curve.csv", "success"),
    "flat": ("learning_curve.csv", "train/greedy_success_rate"),
}


@dataclass
class Run:
    """One finished run's measures."""

    steps: np.ndarray
    success: np.ndarray
    steps_to: float
    auc: float
    final: float
    held_out: float
    wall_s: float


def read_curve(path: Path, column: str) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, success)`` of a curve file."""
    import csv

    with path.open() as f:
        rows = [r for r in csv.DictReader(f) if r.get(column) not in (None, "", "nan")]
    steps = np.array([float(r["step"]) for r in rows])
    success = np.array([float(r[column]) for r in rows])
    keep = ~np.isnan(success)
    return steps[keep], success[keep]


def read_run(s: HierarchySettings, learner: str, seed: int) -> Run:
    """The measures of one run from its directory."""
    out = s.run_dir(learner, seed)
    name, column = _CURVE["flat" if LEARNERS[learner][0] is None else "options"]
    steps, success = read_curve(out / name, column)
    metrics = load_json(out / "metrics.json")
    score = load_json(out / "score.json")
    held = float(np.mean(np.concatenate([np.asarray(v, float) for v in score.values()])))
    return Run(
        steps,
        success,
        steps_to(steps, success, s.threshold, s.budget),
        auc(steps, success, s.budget),
        float(metrics["eval/success_rate"]),
        held,
        float(metrics.get("train/wall_s", np.nan)),
    )


def ci(s: HierarchySettings, values: Sequence[float], seed_offset: int = 0) -> tuple[float, ...]:
    """Mean over seeds and its bootstrap CI."""
    rng = np.random.default_rng([s.bootstrap.seed, seed_offset])
    return seed_bootstrap(
        np.mean, [np.asarray(values)], rng, s.bootstrap.replicates, s.bootstrap.level
    )


def summarise(s: HierarchySettings) -> tuple[dict[str, Any], dict[str, list[Run]]]:
    """``hierarchy/<arena>/...`` summary keys and every run's measures."""
    runs = {name: [read_run(s, name, seed) for seed in s.seeds] for name in s.learners}
    prefix, out = f"hierarchy/{s.arena}", {}
    for i, (name, rs) in enumerate(runs.items()):
        key = f"{prefix}/{name}"
        for what, values in (
            ("success", [r.final for r in rs]),
            ("steps_to_0.9", [r.steps_to for r in rs]),
            ("held_out", [r.held_out for r in rs]),
            ("auc", [r.auc for r in rs]),
        ):
            mean, lo, hi = ci(s, values, i)
            out[f"{key}/{what}"] = mean
            if what != "auc":
                out[f"{key}/{what}_lo"], out[f"{key}/{what}_hi"] = lo, hi
        out[f"{key}/seeds"] = len(rs)
    if "options" in runs and "flat_qlearning" in runs:
        flat = [r.steps_to for r in runs["flat_qlearning"]]
        opts = [r.steps_to for r in runs["options"]]
        rng = np.random.default_rng([s.bootstrap.seed, 99])
        ratio = seed_bootstrap(
            ratio_of_means, [flat, opts], rng, s.bootstrap.replicates, s.bootstrap.level
        )
        out[f"{prefix}/speedup"], out[f"{prefix}/speedup_lo"], out[f"{prefix}/speedup_hi"] = ratio
    for arena in s.skill_arenas:
        values = []
        for seed in sorted(set(s.study_seeds)):
            score = load_json(Path(s.out_dir) / ZERO_SHOT / arena / f"seed{seed}" / "score.json")
            values.append(float(np.mean(score["default"])))
        out[f"{prefix}/zero_shot/{arena}"] = float(np.mean(values))
    return out, runs


def table(s: HierarchySettings, summary: dict[str, Any]) -> str:
    """The markdown table: learner x success, steps to threshold, AUC, held-out success."""
    p = f"hierarchy/{s.arena}"
    level = f"{s.bootstrap.level:.0%}"
    lines = [
        f"| learner | success, default layout [{level} CI] | steps to {s.threshold} "
        f"[{level} CI] | AUC | held-out success [{level} CI] | seeds |",
        "|---|---|---|---|---|---|",
    ]
    for name in s.learners:
        k = f"{p}/{name}"
        lines.append(
            f"| {name} | {summary[f'{k}/success']:.3f} [{summary[f'{k}/success_lo']:.3f}, "
            f"{summary[f'{k}/success_hi']:.3f}] | {summary[f'{k}/steps_to_0.9']:,.0f} "
            f"[{summary[f'{k}/steps_to_0.9_lo']:,.0f}, {summary[f'{k}/steps_to_0.9_hi']:,.0f}] | "
            f"{summary[f'{k}/auc']:.3f} | {summary[f'{k}/held_out']:.3f} "
            f"[{summary[f'{k}/held_out_lo']:.3f}, {summary[f'{k}/held_out_hi']:.3f}] | "
            f"{summary[f'{k}/seeds']} |"
        )
    for arena in s.skill_arenas:
        lines.append(
            f"| zero-shot pi_M of {arena} | {summary[f'{p}/zero_shot/{arena}']:.3f} | – | – | – "
            f"| {len(set(s.study_seeds))} |"
        )
    return "\n".join(lines)
