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

from pipeline.agents import registry
from pipeline.arena.robot import RobotSpec
from pipeline.core.config import load_group
from pipeline.core.io import load_json, load_npz
from pipeline.core.stats import seed_bootstrap
from pipeline.core.timings import CURVE, METRICS, load_metrics
from pipeline.hierarchy.inputs import OPTION_AGENT, agent_config, skill_of
from pipeline.hierarchy.measures import auc, option_preference, ratio_of_means, steps_to
from pipeline.hierarchy.runs import CURVE_COLUMN
from pipeline.hierarchy.settings import LEARNERS, ZERO_SHOT, HierarchySettings
from pipeline.skills.predicate import skill_states


@dataclass
class Run:
    """One finished run's measures."""

    seed: int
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


def read_run(s: HierarchySettings, learner: str, seed: int) -> Run | None:
    """The measures of one run from its directory; None while it has not finished.

    A run not scored on the held-out suite yet has ``held_out`` NaN.
    """
    out = s.run_dir(learner, seed)
    if not (out / METRICS).is_file():
        return None
    steps, success = read_curve(out / CURVE, CURVE_COLUMN)
    metrics = load_metrics(out)
    held = float("nan")
    if (out / "score.json").is_file():
        score = load_json(out / "score.json")
        held = float(np.mean(np.concatenate([np.asarray(v, float) for v in score.values()])))
    return Run(
        seed,
        steps,
        success,
        steps_to(steps, success, s.threshold, s.budget),
        auc(steps, success, s.budget),
        float(metrics["eval/success_rate"]),
        held,
        float(metrics.get("train/wall_s", np.nan)),
    )


def ci(s: HierarchySettings, values: Sequence[float], seed_offset: int = 0) -> tuple[float, ...]:
    """Mean over seeds and its bootstrap CI (NaN for no value)."""
    values = np.asarray(values, dtype=np.float64)
    values = values[~np.isnan(values)]
    if not len(values):
        return (float("nan"),) * 3
    rng = np.random.default_rng([s.bootstrap.seed, seed_offset])
    return seed_bootstrap(np.mean, [values], rng, s.bootstrap.replicates, s.bootstrap.level)


def summarise(s: HierarchySettings) -> tuple[dict[str, Any], dict[str, list[Run]]]:
    """``hierarchy/<arena>/...`` summary keys and the measures of every finished run.

    ``<learner>/seeds`` counts its finished runs (``held_out_seeds`` those scored on the
    suite); the speed-up pairs the seeds both learners have finished.
    """
    found = {name: [read_run(s, name, seed) for seed in s.seeds] for name in s.learners}
    runs = {name: [r for r in rs if r is not None] for name, rs in found.items()}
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
        out[f"{key}/held_out_seeds"] = int(sum(not np.isnan(r.held_out) for r in rs))
        if LEARNERS[name][0] is not None and rs:
            prefs = np.array([preference(s, name, r.seed) for r in rs])
            out[f"{key}/option_greedy_share"] = float(np.nanmean(prefs[:, 0]))
            out[f"{key}/option_q_gap"] = float(np.nanmean(prefs[:, 1]))
    for name in ("flat_qlearning", "flat_dqn"):
        pair = _paired(runs.get(name, []), runs.get("options", []))
        if pair:
            rng = np.random.default_rng([s.bootstrap.seed, 99])
            r = seed_bootstrap(ratio_of_means, pair, rng, s.bootstrap.replicates, s.bootstrap.level)
            tag = "speedup" if name == "flat_qlearning" else "speedup_dqn"
            out[f"{prefix}/{tag}"], out[f"{prefix}/{tag}_lo"], out[f"{prefix}/{tag}_hi"] = r
            out[f"{prefix}/{tag}_seeds"] = len(pair[0])
    for arena in s.skill_arenas:
        values = []
        for seed in sorted(set(s.study_seeds)):
            path = Path(s.out_dir) / ZERO_SHOT / arena / f"seed{seed}" / "score.json"
            if path.is_file():
                values.append(float(np.mean(load_json(path)["default"])))
        if values:
            out[f"{prefix}/zero_shot/{arena}"] = float(np.mean(values))
            out[f"{prefix}/zero_shot/{arena}_seeds"] = len(values)
    return out, runs


def preference(s: HierarchySettings, learner: str, seed: int) -> tuple[float, float]:
    """:func:`~pipeline.hierarchy.measures.option_preference` of one options run's Q-table."""
    cfg = agent_config(s)
    robot = RobotSpec.from_dict(load_group("robot", "default"))
    disc = registry.get(OPTION_AGENT).states(cfg, robot.n_sensors)
    _, data = load_npz(s.run_dir(learner, seed) / "q_high.npz")
    in_skill = skill_states(skill_of(s, robot.n_sensors), disc)
    return option_preference(data["q"], in_skill, robot.n_actions, cfg.q_init)


def _paired(flat: list[Run], opts: list[Run]) -> list[list[float]]:
    """Steps to threshold of the seeds both have finished: ``[flat, options]`` (or [])."""
    mine = {r.seed: r.steps_to for r in opts}
    common = [r for r in flat if r.seed in mine]
    if not common:
        return []
    return [[r.steps_to for r in common], [mine[r.seed] for r in common]]


def table(s: HierarchySettings, summary: dict[str, Any]) -> str:
    """The markdown table: learner x success, steps to threshold, AUC, held-out success.

    A learner with no finished run is left out; seeds are the finished runs (held-out: the
    scored ones).
    """
    p = f"hierarchy/{s.arena}"
    level = f"{s.bootstrap.level:.0%}"
    lines = [
        f"| learner | success, default layout [{level} CI] | steps to {s.threshold} "
        f"[{level} CI] | AUC | held-out success [{level} CI] | seeds (held-out) |",
        "|---|---|---|---|---|---|",
    ]

    def cell(k: str, what: str, form: str) -> str:
        v, lo, hi = (summary[f"{k}/{what}{t}"] for t in ("", "_lo", "_hi"))
        return "–" if np.isnan(v) else f"{v:{form}} [{lo:{form}}, {hi:{form}}]"

    for name in s.learners:
        k = f"{p}/{name}"
        if not summary.get(f"{k}/seeds"):
            continue
        lines.append(
            f"| {name} | {cell(k, 'success', '.3f')} | {cell(k, 'steps_to_0.9', ',.0f')} | "
            f"{summary[f'{k}/auc']:.3f} | {cell(k, 'held_out', '.3f')} | "
            f"{summary[f'{k}/seeds']} ({summary[f'{k}/held_out_seeds']}) |"
        )
    for arena in s.skill_arenas:
        if f"{p}/zero_shot/{arena}" in summary:
            lines.append(
                f"| zero-shot pi_M of {arena} | {summary[f'{p}/zero_shot/{arena}']:.3f} | – | – "
                f"| – | {summary[f'{p}/zero_shot/{arena}_seeds']} |"
            )
    return "\n".join(lines)
