"""One candidate of the optimal-environment search: ``python -m pipeline.stages.design``.

A job takes a layout of an arena family (``family=obstacles``, its parameters as
``layout.<name>=...``, missing ones at the family's defaults, and ``layout_seed``), trains
the agent in it at a fixed budget (``agent.total_steps``) and scores the trained greedy
policy on a held-out suite (``suite=heldout``): that suite score is the job's objective,
returned by the Hydra main so that the Optuna sweeper (``-m``,
``conf/hydra/sweeper/design.yaml``) can maximise it. A parameter out of its range, or a
layout the family refuses (no collision-free path, more cylinders than sites), is refused
in one line before any training; in a search, such a layout instead scores
:data:`UNUSABLE` (0), so that the sampler learns to avoid it.

Writes into ``out_dir`` what a train run writes (the model, ``arena.png``,
``learning_curve.csv``, ...), the layout as a ``conf/arena`` file ``<layout name>.yaml``,
and ``metrics.json`` with the train metrics plus ``design/objective``,
``suite/success_rate`` and the layout's parameters (``layout/<name>``). One MLflow run per
job (stage ``design``), the jobs of a search under one parent run.
"""

import copy
import logging
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

from pipeline.arena.layout import Layout, LayoutError
from pipeline.core.config import container
from pipeline.core.io import checkpoint_dir, load_json, save_json
from pipeline.design.family import arena_spec, load_family, resolve_params, sample_layout
from pipeline.design.scoring import score_train_dir, success_rate
from pipeline.design.suite import Suite, build_suite
from pipeline.runtime.lifecycle import cli, run_or_exit, tracked_stage
from pipeline.runtime.schema import ArenaSchema
from pipeline.runtime.sweep import in_multirun
from pipeline.stages.train import build, train_and_write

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
    save_json(Path(cfg.out_dir) / "metrics.json", metrics)
    return metrics, per_layout


def design_job(cfg: DictConfig, layout: Layout, params: dict[str, float], suite: Suite) -> float:
    """Train and score in ``layout``; write its arena file and metrics into ``out_dir``."""
    from pipeline.design.family import write_arena

    out = Path(cfg.out_dir)
    metrics, _ = train_and_score(cfg, suite)
    note = f"Design candidate: family {cfg.family}, layout_seed {cfg.layout_seed}, "
    note += f"params {short(params)}"
    write_arena(out / f"{layout.name}.yaml", layout, int(cfg.copies), note)
    metrics[OBJECTIVE] = metrics["suite/success_rate"]
    metrics.update({f"layout/{k}": float(v) for k, v in params.items()})
    save_json(out / "metrics.json", metrics)
    log.info("design %s %s: suite %s success rate %.3f", cfg.family, short(params), suite.name,
             metrics[OBJECTIVE])  # fmt: skip
    return metrics[OBJECTIVE]


def run(cfg: DictConfig) -> float:
    """Refuse a bad candidate, build the suite, then train and score inside an MLflow run."""
    try:
        layout, params = candidate(cfg)  # out of range or unusable: one line, nothing run
    except LayoutError as e:
        if not in_multirun():
            raise
        log.warning("%s: scored %s, an unusable layout teaches nothing", e, UNUSABLE)
        return UNUSABLE  # a search learns to avoid it (a failed trial would teach TPE nothing)
    suite = build_suite(container(cfg.suite), container(cfg.robot), container(cfg.rf))
    job = with_arena(cfg, arena_spec(layout, int(cfg.copies)))
    return tracked_stage(lambda c: design_job(c, layout, params, suite), "design")(job)


def objective_of(out_dir: str | Path) -> float:
    """The objective a finished design job wrote into ``out_dir``."""
    return float(load_json(Path(out_dir) / "metrics.json")[OBJECTIVE])


@hydra.main(config_path="../../conf", config_name="design", version_base="1.3")
def main(cfg: DictConfig) -> float:
    """Hydra entry point; returns the objective (the suite success rate) for the sweeper."""
    return run_or_exit(run, cfg)


if __name__ == "__main__":
    cli(main)
