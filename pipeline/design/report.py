"""After an optimal-environment search: the best layout, the study's plots, the comparison.

``python -m pipeline.stages.design_report SWEEP_DIR [--seeds 1 2 3]`` (:func:`report`), and the
:class:`DesignReport` callback of ``conf/design.yaml`` when a search (``-m``) ends, write:

* ``<arena_dir>/designed-<suite>.yaml``: the best trial's layout as a ``conf/arena`` file
  (``arena_dir`` defaults to the sweep directory; ``python -m pipeline.design.family
  promote`` copies it into ``conf/arena/``, where ``arena=designed-<suite>`` loads it);
* ``history.png`` (each trial's suite score and the best so far) and ``importance.png`` /
  ``importance.json`` (each parameter's importance: Optuna's mean-decrease-in-impurity
  evaluator, a random forest fitted to the trials) in the sweep directory;
* ``design_report.md``: the best parameters and a table of the designed layout against the
  ``compare`` arenas (the paper's), each trained at the search's budget and scored on the
  same suite at each of ``seeds`` (default: the search's training seed), mean and 95 % CI.
"""

import logging
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import yaml
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from pipeline.arena.figures import importance_figure, optimisation_history_figure
from pipeline.arena.layout import parse_layout
from pipeline.core.config import container, load_group
from pipeline.core.io import load_json, save_figure, save_json, save_text
from pipeline.design.candidate import (
    OBJECTIVE,
    candidate_name,
    short,
    train_and_score,
    with_arena,
)
from pipeline.design.family import load_family, write_arena
from pipeline.design.scoring import combine_seeds
from pipeline.design.suite import build_suite

log = logging.getLogger(__name__)


def job_order(path: Path) -> list[Any]:
    """Sort key of paths below a sweep directory: job 2 before job 10."""
    return [(0, int(part), "") if part.isdigit() else (1, 0, part) for part in path.parts]


def trial_dirs(sweep_dir: Path) -> list[Path]:
    """The out_dirs of the search's finished jobs (a ``metrics.json`` with the objective)."""
    found = []
    for path in sorted(sweep_dir.glob("*/**/metrics.json"), key=job_order):
        if path.parts[len(sweep_dir.parts)] != "compare" and OBJECTIVE in load_json(path):
            found.append(path.parent)
    return found


def best_trial(sweep_dir: Path) -> Path:
    """The out_dir of the job with the highest objective, the first such job on a tie.

    Raises:
        ValueError: when no job of the search has finished.

    """
    dirs = trial_dirs(sweep_dir)
    if not dirs:
        raise ValueError(f"{sweep_dir}: no finished design job (metrics.json with {OBJECTIVE})")
    return max(dirs, key=lambda d: load_json(d / "metrics.json")[OBJECTIVE])


def layout_params(metrics: dict[str, float]) -> dict[str, float]:
    """The layout parameters a design job recorded in its metrics (``layout/<name>``)."""
    return short(
        {k.removeprefix("layout/"): v for k, v in metrics.items() if k.startswith("layout/")}
    )


def write_designed(best: Path, family: str, suite: str, arena_dir: Path) -> Path:
    """The best job's layout as ``<arena_dir>/designed-<suite>.yaml``; its path."""
    spec = yaml.safe_load((best / f"{candidate_name(family)}.yaml").read_text())
    layout = replace(parse_layout(spec), name=f"designed-{suite}")
    metrics = load_json(best / "metrics.json")
    path = arena_dir / f"{layout.name}.yaml"
    note = (
        f"Designed for suite {suite}: family {family}, params {layout_params(metrics)}\n"
        f"suite success rate {metrics[OBJECTIVE]:.3f} in the search ({best})\n"
        "(python -m pipeline.stages.design -m, pipeline/stages/design_report.py)"
    )
    write_arena(path, layout, int(load_family(family)["copies"]), note)
    return path


def study_plots(sweep_dir: Path, storage_url: str, study_name: str) -> dict[str, float]:
    """``history.png``, ``importance.png`` and ``importance.json`` of the study; importances."""
    import optuna

    from pipeline.design.search import load_study

    study = load_study(storage_url, study_name)
    values = [t.value if t.state.name == "COMPLETE" else None for t in study.trials]
    save_figure(sweep_dir / "history.png", optimisation_history_figure(values, study_name))
    complete = [v for v in values if v is not None]
    if len(complete) < 2 or len(set(complete)) < 2:
        log.warning("%s: too few distinct trial values for parameter importances", study_name)
        return {}
    evaluator = optuna.importance.MeanDecreaseImpurityImportanceEvaluator(seed=0)
    importance = dict(optuna.importance.get_param_importances(study, evaluator=evaluator))
    importance = {k.removeprefix("layout."): float(v) for k, v in importance.items()}
    save_json(sweep_dir / "importance.json", importance)
    save_figure(sweep_dir / "importance.png", importance_figure(importance, study_name))
    return importance


def compare(
    cfg: DictConfig,
    arenas: dict[str, dict[str, Any]],
    seeds: Sequence[int],
    out: Path,
    suite_cfg: dict[str, Any],
) -> list[dict[str, Any]]:
    """Each arena trained at ``cfg``'s budget at every seed and scored on ``suite_cfg``."""
    suite = build_suite(suite_cfg, container(cfg.robot), container(cfg.rf))
    rows = []
    for name, spec in arenas.items():
        per_seed, in_arena = [], []
        for seed in seeds:
            job = with_arena(cfg, {**spec, "copies": int(cfg.copies)})
            job.seed, job.out_dir = int(seed), str(out / f"{name}-seed{seed}")
            metrics, per_layout = train_and_score(job, suite)
            per_seed.append(per_layout)
            in_arena.append(metrics["eval/success_rate"])
        s = combine_seeds(per_seed)
        rows.append(
            {"arena": name, "suite": s.mean, "lo": s.lo, "hi": s.hi,
             "in_arena": sum(in_arena) / len(in_arena), "seeds": list(seeds)}
        )  # fmt: skip
        log.info("%s: suite %s %.3f [%.3f, %.3f]", name, suite.name, s.mean, s.lo, s.hi)
    return rows


def table(rows: Sequence[dict[str, Any]], suite: str) -> str:
    """The comparison as a Markdown table."""
    lines = [
        f"| arena | {suite} success rate | 95 % CI | success in its own arena | seeds |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['arena']} | {r['suite']:.3f} | [{r['lo']:.3f}, {r['hi']:.3f}] | "
            f"{r['in_arena']:.3f} | {', '.join(map(str, r['seeds']))} |"
        )
    return "\n".join(lines)


def report(
    sweep_dir: str | Path,
    cfg: DictConfig,
    storage_url: str | None = None,
    seeds: Sequence[int] | None = None,
    suite_cfg: dict[str, Any] | None = None,
) -> Path:
    """Everything of the module docstring for the search in ``sweep_dir``; the report's path.

    ``cfg``: the search's task config (its ``multirun.yaml`` without ``hydra``). The
    comparison trains at ``seeds`` (default: the search's seed) and scores on ``suite_cfg``
    (default: the search's suite); with either changed, the report is
    ``design_report-<suite>-seeds<seeds>.md`` (and ``.json``), else ``design_report.md``.
    """
    sweep_dir = Path(sweep_dir)
    family, suite = str(cfg.family), str(cfg.suite.name)
    best = best_trial(sweep_dir)
    designed = write_designed(best, family, suite, Path(cfg.arena_dir or sweep_dir))
    print(f"best layout: {designed} (from {best})", flush=True)
    print(f"to train in it: python -m pipeline.design.family promote {designed}", flush=True)
    url = storage_url or f"sqlite:///{sweep_dir}/optuna.db"
    importance = study_plots(sweep_dir, url, f"design-{family}-{suite}")
    arenas = {designed.stem: yaml.safe_load(designed.read_text())}
    arenas.update({name: load_group("arena", name) for name in cfg.compare})
    seeds = list(seeds or [int(cfg.seed)])
    suite_cfg = suite_cfg or container(cfg.suite)
    rows = compare(cfg, arenas, seeds, sweep_dir / "compare", suite_cfg)
    judged = str(suite_cfg["name"])
    stem = "design_report"
    if (judged, seeds) != (suite, [int(cfg.seed)]):
        stem += f"-{judged}-seeds{'_'.join(map(str, seeds))}"
    metrics = load_json(best / "metrics.json")
    params = layout_params(metrics)
    text = (
        f"# Design search {sweep_dir.name}: family {family}, suite {suite}\n\n"
        f"Comparison on suite {judged}, training seeds {seeds}.\n\n"
        f"{len(trial_dirs(sweep_dir))} finished trials; best: {metrics[OBJECTIVE]:.3f} "
        f"with {params} ({best})\n\nParameter importance (mean decrease in impurity): "
        f"{', '.join(f'{k} {v:.2f}' for k, v in importance.items()) or 'n/a'}\n\n"
        f"{table(rows, judged)}\n"
    )
    save_text(sweep_dir / f"{stem}.md", text)
    save_json(sweep_dir / f"{stem}.json", {"best": str(best), "params": params, "rows": rows})
    print(text, flush=True)
    return sweep_dir / f"{stem}.md"


CONFIG = "design_config.yaml"  # the search's task config, saved in its sweep directory


def task_config(config: DictConfig) -> DictConfig:
    """``config`` without its ``hydra`` node."""
    return OmegaConf.masked_copy(config, [k for k in config if k != "hydra"])


class DesignReport(Callback):
    """Save the search's config when it starts, write its report when it ends."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        """``design_config.yaml`` in the sweep directory: what the report CLI reads."""
        sweep_dir = Path(config.hydra.sweep.dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        save_text(sweep_dir / CONFIG, OmegaConf.to_yaml(task_config(config)))

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        """The report of this sweep, with the study at the sweeper's storage."""
        storage = OmegaConf.select(config, "hydra.sweeper.storage.url")
        try:
            report(config.hydra.sweep.dir, task_config(config), storage)
        except ValueError as e:  # e.g. every trial failed: say so, do not hide the sweep's end
            log.error("design report: %s", e)
