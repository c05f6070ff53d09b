"""Hydra multirun summary: every job notes its outcome, the sweep prints one table.

Each training job of a multirun writes ``job_summary.json`` into its Hydra job directory
(``<sweep dir>/<job num>/``), a job that fails its error (:func:`write_job_failure`); the
:class:`SweepSummary` callback, registered in ``conf/config.yaml``, rewrites
``summary.md`` and ``summary.csv`` in the sweep directory after every job (so a sweep with
a failed job still has its summary: Hydra's sweeper then ends with that job's error) and
prints the table when the sweep ends (whatever the launcher).
"""

import json
import logging
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.core.utils import JobReturn, JobStatus
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from pipeline.core.io import save_csv, save_json, save_text

log = logging.getLogger(__name__)

COLUMNS = (
    "job", "status", "arena", "agent", "seed", "success_rate", "steps", "wall_s", "out_dir",
    "error",
)  # fmt: skip
SUMMARY = "job_summary.json"


def in_multirun() -> bool:
    """Whether this process runs a job of a Hydra multirun."""
    return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN


def _save(cfg: DictConfig, row: dict[str, Any]) -> None:
    hc = HydraConfig.get()
    unit = {
        "job": hc.job.num,
        "arena": OmegaConf.select(cfg, "arena.name"),
        "agent": OmegaConf.select(cfg, "agent.name"),
        "seed": OmegaConf.select(cfg, "seed"),
        "out_dir": str(OmegaConf.select(cfg, "out_dir")),
    }
    save_json(Path(hc.runtime.output_dir) / SUMMARY, {**unit, **row})


def write_job_summary(cfg: DictConfig, metrics: dict[str, float]) -> None:
    """In a multirun, note this job's outcome in its Hydra job directory."""
    if in_multirun():
        _save(
            cfg,
            {
                "status": "ok",
                "success_rate": metrics["eval/success_rate"],
                "steps": int(metrics["train/steps"]),
                "wall_s": metrics["train/wall_s"] + metrics["eval/wall_s"],
                "error": "",
            },
        )


def write_job_failure(cfg: DictConfig, error: BaseException) -> None:
    """In a multirun, note that this job failed, and why, in its Hydra job directory."""
    if in_multirun():
        nan = float("nan")
        row = {"status": "failed", "success_rate": nan, "steps": 0, "wall_s": nan}
        _save(cfg, {**row, "error": str(error).splitlines()[0] if str(error) else repr(error)})


def collect(sweep_dir: Path) -> list[dict[str, Any]]:
    """The job summaries found under ``sweep_dir``, in job order."""
    rows = [json.loads(p.read_text()) for p in sweep_dir.glob(f"*/{SUMMARY}")]
    return sorted(rows, key=lambda r: r["job"])


def table(rows: list[dict[str, Any]]) -> str:
    """The summaries as a Markdown table (a failed job: its error instead of results)."""
    lines = [
        "| job | arena | agent | seed | success rate | steps | wall s | out_dir |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        unit = f"| {r['job']} | {r['arena']} | {r['agent']} | {r['seed']} |"
        if r.get("status", "ok") == "failed":
            lines.append(f"{unit} FAILED: {r['error']} | | | {r['out_dir']} |")
        else:
            lines.append(
                f"{unit} {r['success_rate']:.3f} | {r['steps']:,} | {r['wall_s']:.1f} | "
                f"{r['out_dir']} |"
            )
    return "\n".join(lines)


def write_summary(sweep_dir: Path) -> list[dict[str, Any]]:
    """``summary.md`` and ``summary.csv`` of the jobs that have ended so far; their rows."""
    rows = collect(sweep_dir)
    if rows:
        save_text(sweep_dir / "summary.md", table(rows) + "\n")
        save_csv(sweep_dir / "summary.csv", [{k: r.get(k, "") for k in COLUMNS} for r in rows])
    return rows


class SweepSummary(Callback):
    """Keep the table of a sweep up to date, and print it when the sweep ends."""

    def on_job_end(self, config: DictConfig, job_return: JobReturn, **kwargs: Any) -> None:
        """Note a job that failed before it could (an unexpected error), then the table."""
        output_dir = Path(config.hydra.runtime.output_dir)
        if job_return.status == JobStatus.FAILED and not (output_dir / SUMMARY).is_file():
            write_job_failure(config, job_return._return_value)
        write_summary(Path(config.hydra.sweep.dir))

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        """Print the sweep's table."""
        sweep_dir = Path(config.hydra.sweep.dir)
        rows = write_summary(sweep_dir)
        if not rows:
            log.warning("sweep %s: no job summaries found", sweep_dir)
            return
        failed = sum(r.get("status") == "failed" for r in rows)
        print(f"\nsweep summary ({len(rows)} jobs, {failed} failed, {sweep_dir}):", flush=True)
        print(table(rows), flush=True)
