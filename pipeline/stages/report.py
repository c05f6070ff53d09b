"""The study's report: ``python -m pipeline.stages.report``.

Reads the artefacts of the study (``conf/study.yaml``) and writes into ``out_dir``
(``reports/``): ``index.md`` (the numbers and the figures, in the paper's order; also as
``index.html``, one page with the figures embedded, which MLflow's viewer shows as a page),
``fig1_arenas.png``, ``fig2_trajectories.png``, ``fig3_skill_rf.png``, ``learning_curves.png``,
``agreement.png`` (+ ``agreement.csv`` for ``dvc plots``), ``transfer.png``, ``order.png``
(the partial order over the arenas) and ``summary.json``. Runs no simulation; a missing
artefact names the stage to run.
"""

from omegaconf import DictConfig

from pipeline.report.index import write_report
from pipeline.runtime.lifecycle import cli, run_or_exit, stage_main, tracked_stage


def run(cfg: DictConfig) -> dict:
    """Write the study's report into ``out_dir`` (:mod:`pipeline.report.index`)."""
    return write_report(cfg)


@stage_main("report")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run_or_exit(tracked_stage(run, "report", "summary.json"), cfg)


if __name__ == "__main__":
    cli(main)
