"""Hydra entry points, one per pipeline stage (``python -m pipeline.stages.<name>``)."""

import logging
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from omegaconf import DictConfig, OmegaConf

from pipeline.config import config_dirs, malformed_yaml
from pipeline.schema import check_values  # also registers the config schemas with Hydra

T = TypeVar("T")
log = logging.getLogger(__name__)


def cli(main: Callable[[], Any]) -> None:
    """Run a stage's Hydra ``main``; a malformed YAML file in its config tree is one line.

    (Hydra would print the parser's traceback.) The files are parsed first, ~10 ms.
    """
    problem = malformed_yaml(config_dirs(sys.argv[1:]))
    if problem:
        sys.exit(f"error: {problem}")
    main()


def run_or_exit(run: Callable[[DictConfig], T], cfg: DictConfig) -> T:
    """Run a stage; a bad input (``ValueError``/``FileNotFoundError``) ends it with one line.

    The config's values are checked first (:func:`~pipeline.schema.check_values`). The
    message is logged and printed as ``error: ...`` and the process exits with status 1.
    """
    try:
        check_values(cfg)
        return run(cfg)
    except (ValueError, FileNotFoundError) as e:
        log.error("%s", e)
        sys.exit(f"error: {e}")


def run_name(cfg: DictConfig, stage: str) -> str:
    """``<stage>-<arena>-<agent>[-<skill>][-<rule>]-seed<seed>``: the MLflow run name."""
    parts = [stage]
    for key in ("arena", "agent", "skill"):
        node = cfg.get(key)
        if node is not None and "name" in node:
            parts.append(str(node.name))
    if "rule" in cfg:
        parts.append(str(cfg.rule))
    return "-".join(parts) + (f"-seed{cfg.seed}" if "seed" in cfg else "")


#: Config keys naming a stage's input directories, and the stage that writes each.
UPSTREAM = {"train_dir": "train", "extract_dir": "extract", "reference_train_dir": "train"}


def upstream_tags(cfg: DictConfig) -> dict[str, str]:
    """``upstream.<key>``: the MLflow run that wrote each input directory of the stage.

    E.g. ``upstream.train_dir`` of an extract run is the id of the train run whose
    ``out_dir`` it reads (``upstream.retrain_dirs.<rule>`` for verify); inputs no finished
    run wrote get no tag.
    """
    from pipeline.tracking import stage_runs

    wanted = [(key, stage, OmegaConf.select(cfg, key)) for key, stage in UPSTREAM.items()]
    retrain = OmegaConf.select(cfg, "retrain_dirs") or {}
    wanted += [(f"retrain_dirs.{rule}", "retrain", path) for rule, path in retrain.items()]
    wanted = [(key, stage, path) for key, stage, path in wanted if path]
    runs = {stage: stage_runs(cfg.tracking, stage) for stage in {s for _, s, _ in wanted}}
    return {
        f"upstream.{key}": found[1]
        for key, stage, path in wanted
        if (found := runs[stage].get(os.path.abspath(str(path))))
    }


def tracked_stage(
    run: Callable[[DictConfig], T], stage: str, metrics_file: str | None = "metrics.json"
) -> Callable[[DictConfig], T]:
    """``run`` inside one MLflow run (``cfg.tracking``) that logs ``out_dir`` when it ends.

    The tracking store is checked before ``run`` starts (by
    :func:`~pipeline.tracking.tracked_run`), so a dead server stops the stage before any
    work; the run is tagged ``stage`` (and MLflow's source tags), named by :func:`run_name`
    and described by its headline (:mod:`pipeline.stages.headlines`); it names the runs
    that wrote its inputs (:func:`upstream_tags`). A stage of one agent
    also logs that agent's model (:meth:`~pipeline.agents.base.Agent.log_model`).
    """
    from pipeline.stages.headlines import headline
    from pipeline.tracking import tracked_run

    tags = {
        "stage": stage,
        "mlflow.source.name": f"python -m pipeline.stages.{stage}",
        "mlflow.source.type": "LOCAL",
    }

    def tracked(cfg: DictConfig) -> Any:
        with tracked_run(cfg.tracking, cfg, tags=tags, run_name=run_name(cfg, stage)) as tracker:
            tracker.set_tags(upstream_tags(cfg) if tracker.enabled else {})
            result = run(cfg)
            out = Path(cfg.out_dir)
            final = tracker.log_outputs(out, metrics_file)
            line = headline(stage, final)
            if line:
                tracker.describe(line)
            agent = OmegaConf.select(cfg, "agent.name")  # stages of one agent
            if agent is not None:
                from pipeline.agents import registry

                registry.get(str(agent)).log_model(tracker, out)
        return result

    return tracked
