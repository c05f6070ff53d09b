"""The transfer matrix: every policy of the study evaluated in every target arena.

The greedy policy trained in arena i (the train stage's ``out_dir``) is evaluated in arena j,
for every agent, pair and training seed, from the same fixed starts as the train stage's own
evaluation (:func:`evaluate_policies`). :func:`transfer_rows` and :func:`nested` give the
seed of the tables; :func:`start_successes` every seed's per-start successes, which the
partial order (:mod:`pipeline.transfer.order`) reads.
"""

import logging
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from pipeline.agents import registry
from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.arena.evaluate import Evaluation, evaluate
from pipeline.core.config import load_group
from pipeline.core.paths import train_dir
from pipeline.transfer.order import Order, OrderSettings, Successes, partial_order

log = logging.getLogger(__name__)


def targets(cfg: DictConfig) -> list[str]:
    """The arenas every policy is evaluated in: the study's, then ``extra_targets``."""
    names = list(cfg.study.arenas)
    return names + [a for a in cfg.extra_targets if a not in names]


def same_robot(policies: dict[tuple[Any, ...], tuple[Any, dict[str, Any]]]) -> None:
    """Refuse policies trained with different robots or universal RFs (one arena batch each).

    ``policies`` are keyed by agent, the arena trained in and (in the stage) the seed.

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


Key = tuple[str, str, str, int]  # agent, trained in, evaluated in, seed


def evaluated_seeds(cfg: DictConfig) -> list[int]:
    """Every training seed of the study (``seeds``), and the tables' ``seed`` if not among them."""
    seeds = [int(s) for s in cfg.study.seeds]
    return seeds + [int(cfg.study.seed)] * (int(cfg.study.seed) not in seeds)


def evaluate_policies(cfg: DictConfig) -> dict[Key, Evaluation]:
    """Every policy of the study (agent x arena x seed) from the fixed starts of every target."""
    sources = {
        (agent, arena, seed): train_dir(arena, agent, seed, Path(cfg.artifacts))
        for agent in cfg.study.agents
        for arena in cfg.study.arenas
        for seed in evaluated_seeds(cfg)
    }
    arenas = {name: load_group("arena", name) for name in targets(cfg)}  # unknown: fail now
    policies = {  # missing: fail now
        key: registry.load_model(registry.get(key[0]), path) for key, path in sources.items()
    }
    same_robot(policies)
    batches: dict[str, tuple[ArenaBatch, np.ndarray]] = {}  # per target: batch, its starts
    out = {}
    try:
        for (agent, trained_in, seed), (policy, meta) in policies.items():
            for evaluated_in, spec in arenas.items():
                if evaluated_in not in batches:
                    batch = make_arena_batch(spec, robot=meta["robot"], rf=meta["rf"])
                    starts = batch.sample_starts(
                        np.random.default_rng(cfg.eval.seed), int(cfg.eval.episodes)
                    )
                    batches[evaluated_in] = batch, starts
                batch, starts = batches[evaluated_in]
                ev = evaluate(batch, policy.act, starts, record=0)
                out[agent, trained_in, evaluated_in, seed] = ev
                log.info(
                    "%s trained in %s (seed %d), evaluated in %s: success %.3f",
                    agent,
                    trained_in,
                    seed,
                    evaluated_in,
                    ev.success.mean(),
                )
    finally:
        for batch, _ in batches.values():
            batch.close()
    return out


def transfer_rows(evaluations: dict[Key, Evaluation], seed: int) -> list[dict[str, Any]]:
    """One row per agent x trained-in x evaluated-in of ``seed``: success rate and mean steps."""
    return [
        {
            "agent": agent,
            "trained_in": trained_in,
            "evaluated_in": evaluated_in,
            "success_rate": float(ev.success.mean()),
            "mean_steps": float(ev.steps.mean()),
        }
        for (agent, trained_in, evaluated_in, s), ev in evaluations.items()
        if s == seed
    ]


def start_successes(
    evaluations: dict[Key, Evaluation], cfg: DictConfig
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """``transfer_starts.npz``: per agent, success (trained in, evaluated in, seed, start)."""
    trained, evaluated, seeds = list(cfg.study.arenas), targets(cfg), list(cfg.study.seeds)
    meta = {
        "axes": ["trained_in", "evaluated_in", "seed", "start"],
        "trained_in": trained,
        "evaluated_in": evaluated,
        "seeds": [int(s) for s in seeds],
        "eval": {"episodes": int(cfg.eval.episodes), "seed": int(cfg.eval.seed)},
    }
    arrays = {
        f"success_{agent}": np.array(
            [
                [[evaluations[agent, a, b, int(s)].success for s in seeds] for b in evaluated]
                for a in trained
            ]
        )
        for agent in cfg.study.agents
    }
    return meta, arrays


def successes(meta: dict[str, Any], success: np.ndarray) -> Successes:
    """One agent's array of :func:`start_successes` as the order's input: trained arenas only."""
    trained, evaluated = meta["trained_in"], meta["evaluated_in"]
    return {
        a: {b: list(success[i, evaluated.index(b)]) for b in trained if b in evaluated}
        for i, a in enumerate(trained)
    }


def order_record(meta: dict[str, Any], success: np.ndarray, settings: OrderSettings) -> Order:
    """The partial order of one agent over the study's arenas (every seed)."""
    return partial_order(successes(meta, success), settings)


def nested(rows: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, float]]]:
    """``{agent: {trained_in: {evaluated_in: success_rate}}}``."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for r in rows:
        out.setdefault(r["agent"], {}).setdefault(r["trained_in"], {})[r["evaluated_in"]] = r[
            "success_rate"
        ]
    return out


def flat_metrics(matrix: dict[str, dict[str, dict[str, float]]]) -> dict[str, float]:
    """``transfer/<agent>/<trained_in>/<evaluated_in>``: each cell as a metric."""
    return {
        f"transfer/{agent}/{trained}/{evaluated}": value
        for agent, rows in matrix.items()
        for trained, row in rows.items()
        for evaluated, value in row.items()
    }
