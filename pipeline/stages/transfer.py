"""The transfer matrix: ``python -m pipeline.stages.transfer``.

Evaluates the greedy policy trained in arena i (the train stage's ``out_dir``) in arena j,
for every agent, pair and training seed of the study (``conf/study.yaml``), from the same
fixed starts as the train stage's own evaluation. The diagonal repeats the train stage's
``eval/success_rate``; off the diagonal it shows which skills carry over to other arenas.
Writes into ``out_dir``:

* ``transfer.json`` (``{agent: {trained_in: {evaluated_in: rate}}}``), ``transfer.csv``
  (one row per agent x pair), ``transfer.png`` (heat maps) and ``metrics.json``: the
  study's ``seed``, the seed of the tables;
* ``transfer_starts.npz``: every seed's per-start successes, ``success_<agent>`` of shape
  (trained in, evaluated in, seed, start), the axes' names in its ``meta``;
* ``order.json`` and ``order.png``: the partial order over the study's arenas
  (:mod:`pipeline.transfer.order`, settings ``order`` of ``conf/transfer.yaml``), per agent. An
  ``extra_targets`` arena has no policy of its own, so it is evaluated but not ordered.
"""

from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from pipeline.arena.figures import transfer_figure
from pipeline.core.config import structured
from pipeline.core.io import save_csv, save_figure, save_json, save_npz
from pipeline.runtime.lifecycle import cli, run_or_exit, stage_main, tracked_stage
from pipeline.transfer.matrix import (
    evaluate_policies,
    flat_metrics,
    nested,
    order_record,
    start_successes,
    targets,
    transfer_rows,
)
from pipeline.transfer.order import OrderSettings
from pipeline.transfer.order_report import order_figure


def run(cfg: DictConfig) -> dict[str, Any]:
    """Evaluate every policy of the study in every target arena; write the matrix and order."""
    settings = structured(OrderSettings, cfg.order, "order")  # bad values: refused now
    evaluations = evaluate_policies(cfg)
    rows = transfer_rows(evaluations, int(cfg.study.seed))
    matrix = nested(rows)
    out = Path(cfg.out_dir)
    meta, arrays = start_successes(evaluations, cfg)
    save_npz(out / "transfer_starts.npz", meta, **arrays)
    orders = {a: order_record(meta, arrays[f"success_{a}"], settings) for a in cfg.study.agents}
    unordered = [b for b in targets(cfg) if b not in cfg.study.arenas]
    save_json(
        out / "order.json",
        {
            agent: {
                **order.to_json(),
                "unordered_targets": {
                    b: f"no policy trained in {b}: add it to conf/study.yaml arenas to order it"
                    for b in unordered
                },
            }
            for agent, order in orders.items()
        },
    )
    save_figure(out / "order.png", order_figure(orders))
    save_csv(out / "transfer.csv", rows)
    save_figure(
        out / "transfer.png",
        transfer_figure(matrix, list(cfg.study.arenas), targets(cfg), int(cfg.eval.episodes)),
    )
    save_json(out / "transfer.json", matrix)
    save_json(out / "metrics.json", flat_metrics(matrix))
    return matrix


@stage_main("transfer")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run_or_exit(tracked_stage(run, "transfer"), cfg)


if __name__ == "__main__":
    cli(main)
