"""One candidate of the optimal-environment search: its layout, trained and scored on a suite.

:func:`candidate` draws the job's layout from its family (parameters at the family's
defaults where not given, refused in one line when out of range or unusable);
:func:`design_job` trains the agent in it (:mod:`pipeline.agents.training`) and scores
the greedy policy on the held-out suite: that suite score is the objective
(:data:`OBJECTIVE`) the search maximises.
"""

import copy
import logging
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from pipeline.agents.training import build, train_and_write
from pipeline.arena.layout import Layout
from pipeline.arena.schema import ArenaSchema
from pipeline.core.config import container
from pipeline.core.io import load_json
from pipeline.core.staging import checkpoint_dir
from pipeline.core.timings import save_metrics
from pipeline.design.family import load_family, resolve_params, sample_layout, write_arena
from pipeline.design.scoring import score_train_dir, success_rate
from pipeline.design.suite import Suite

log = logging.getLogger(__name__)

OBJECTIVE = "design/objective"
UNUSABLE = 0.0  # the objective of a layout a search proposes that the family refuses


def candidate_name(family: str) -> str:
    """The name of a design job's layout (and of its ``conf/arena`` file in ``out_dir``)."""
    return f"{family}-candidate"


def short(params: dict[str, float]) -> dict[str, float]:
    """``params`` to 4 significant digits, counts as integers (for notes and logs)."""
    return {k: int(v) if float(v).is_integer() else float(f"{v:.4g}") for k, v in params.items()}


def candidate(cfg: DictConfig) -> tuple[Layout, dict[str, float]]:
    """The job's layout and its full parameter set (ValueError/LayoutError: one line)."""
    family = load_family(str(cfg.family))
    params = resolve_params(family, container(cfg.layout))
    layout = sample_layout(
        family,
        params,
        int(cfg.layout_seed),
        name=candidate_name(str(cfg.family)),
        robot=container(cfg.robot),
        rf=container(cfg.rf),
    )
    return layout, params


def with_arena(cfg: DictConfig, spec: dict[str, Any]) -> DictConfig:
    """A copy of ``cfg`` whose ``arena`` is ``spec`` (a ``conf/arena`` mapping)."""
    out = copy.deepcopy(cfg)
    out.arena = OmegaConf.merge(OmegaConf.structured(ArenaSchema), spec)  # checked as arenas are
    return out


def train_and_score(
    cfg: DictConfig, suite: Suite
) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Train the agent in ``cfg.arena`` into ``cfg.out_dir``, score it on ``suite``.

    Returns (and writes to ``metrics.json``) the train metrics with ``suite/success_rate``,
    and the success per start of every suite layout.
    """
    batch, agent, config = build(cfg)
    try:
        metrics = train_and_write(cfg, batch, agent, config, checkpoint_dir(cfg.out_dir))
    finally:
        batch.close()
    per_layout = score_train_dir(cfg.out_dir, suite, str(cfg.agent.name))
    metrics["suite/success_rate"] = success_rate(per_layout)
    save_metrics(cfg.out_dir, metrics)
    return metrics, per_layout


def design_job(cfg: DictConfig, layout: Layout, params: dict[str, float], suite: Suite) -> float:
    """Train and score in ``layout``; write its arena file and metrics into ``out_dir``."""
    out = Path(cfg.out_dir)
    metrics, _ = train_and_score(cfg, suite)
    note = f"Design candidate: family {cfg.family}, layout_seed {cfg.layout_seed}, "
    note += f"params {short(params)}"
    write_arena(out / f"{layout.name}.yaml", layout, int(cfg.copies), note)
    metrics[OBJECTIVE] = metrics["suite/success_rate"]
    metrics.update({f"layout/{k}": float(v) for k, v in params.items()})
    save_metrics(out, metrics)
    log.info("design %s %s: suite %s success rate %.3f", cfg.family, short(params), suite.name,
             metrics[OBJECTIVE])  # fmt: skip
    return metrics[OBJECTIVE]


def objective_of(out_dir: str | Path) -> float:
    """The objective a finished design job wrote into ``out_dir``."""
    return float(load_json(Path(out_dir) / "metrics.json")[OBJECTIVE])
