"""The transfer matrix: ``python -m pipeline.stages.transfer``.

Evaluates the greedy policy trained in arena i (the train stage's ``out_dir``) in arena j,
for every agent and pair of the study (``conf/study.yaml``), from the same fixed starts as
the train stage's own evaluation. The diagonal repeats the train stage's
``eval/success_rate``; off the diagonal it shows which skills carry over to other arenas.
Writes into ``out_dir``: ``transfer.json`` (``{agent: {trained_in: {evaluated_in: rate}}}``),
``transfer.csv`` (one row per agent x pair) and ``transfer.png`` (heat maps).
"""

import logging
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig

from pipeline.agents import registry
from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.arena.evaluate import evaluate
from pipeline.config import load_group
from pipeline.io import save_csv, save_figure, save_json
from pipeline.plots import transfer_figure
from pipeline.stages import cli, run_or_exit, tracked_stage
from pipeline.study import train_dir

log = logging.getLogger(__name__)


def targets(cfg: DictConfig) -> list[str]:
    """The arenas every policy is evaluated in: the study's, then ``extra_targets``."""
    names = list(cfg.study.arenas)
    return names + [a for a in cfg.extra_targets if a not in names]


def same_robot(policies: dict[tuple[str, str], tuple[Any, dict[str, Any]]]) -> None:
    """Refuse policies trained with different robots or universal RFs (one arena batch each).

    Raises:
        ValueError: naming the first policy that differs from the first one.

    """
    (first, (_, meta0)), *rest = policies.items()
    for key, (_, meta) in rest:
        for part in ("robot", "rf"):
            if meta[part] != meta0[part]:
                raise ValueError(
                    f"{key[0]} trained in {key[1]} used another {part} config than {first[0]} "
                    f"trained in {first[1]}: retrain them with the same conf/{part}"
                )


def transfer_rows(cfg: DictConfig) -> list[dict[str, Any]]:
    """One row per agent x trained-in x evaluated-in: success rate and mean steps."""
    sources = {
        (agent, arena): train_dir(arena, agent, int(cfg.study.seed), Path(cfg.artifacts))
        for agent in cfg.study.agents
        for arena in cfg.study.arenas
    }
    arenas = {name: load_group("arena", name) for name in targets(cfg)}  # unknown: fail now
    policies = {  # missing: fail now
        (agent, arena): registry.load_model(registry.get(agent), path)
        for (agent, arena), path in sources.items()
    }
    same_robot(policies)
    batches: dict[str, tuple[ArenaBatch, np.ndarray]] = {}  # per target: batch, its starts
    rows = []
    try:
        for (agent, trained_in), (policy, meta) in policies.items():
            for evaluated_in, spec in arenas.items():
                if evaluated_in not in batches:
                    batch = make_arena_batch(spec, robot=meta["robot"], rf=meta["rf"])
                    starts = batch.sample_starts(
                        np.random.default_rng(cfg.eval.seed), int(cfg.eval.episodes)
                    )
                    batches[evaluated_in] = batch, starts
                batch, starts = batches[evaluated_in]
                ev = evaluate(batch, policy.act, starts, record=0)
                rows.append(
                    {
                        "agent": agent,
                        "trained_in": trained_in,
                        "evaluated_in": evaluated_in,
                        "success_rate": float(ev.success.mean()),
                        "mean_steps": float(ev.steps.mean()),
                    }
                )
                log.info(
                    "%s trained in %s, evaluated in %s: success %.3f",
                    agent,
                    trained_in,
                    evaluated_in,
                    rows[-1]["success_rate"],
                )
    finally:
        for batch, _ in batches.values():
            batch.close()
    return rows


def nested(rows: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, float]]]:
    """``{agent: {trained_in: {evaluated_in: success_rate}}}``."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for r in rows:
        out.setdefault(r["agent"], {}).setdefault(r["trained_in"], {})[r["evaluated_in"]] = r[
            "success_rate"
        ]
    return out


def run(cfg: DictConfig) -> dict[str, Any]:
    """Evaluate every policy of the study in every target arena and write the matrix."""
    rows = transfer_rows(cfg)
    matrix = nested(rows)
    out = Path(cfg.out_dir)
    save_csv(out / "transfer.csv", rows)
    save_figure(
        out / "transfer.png",
        transfer_figure(matrix, list(cfg.study.arenas), targets(cfg), int(cfg.eval.episodes)),
    )
    save_json(out / "transfer.json", matrix)
    save_json(out / "metrics.json", flat_metrics(matrix))
    return matrix


def flat_metrics(matrix: dict[str, dict[str, dict[str, float]]]) -> dict[str, float]:
    """``transfer/<agent>/<trained_in>/<evaluated_in>``: each cell as a metric."""
    return {
        f"transfer/{agent}/{trained}/{evaluated}": value
        for agent, rows in matrix.items()
        for trained, row in rows.items()
        for evaluated, value in row.items()
    }


@hydra.main(config_path="../../conf", config_name="transfer", version_base="1.3")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run_or_exit(tracked_stage(run, "transfer"), cfg)


if __name__ == "__main__":
    cli(main)
