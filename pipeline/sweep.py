"""Hydra multirun summary: every job notes its outcome, the sweep prints one table.

Each training job of a multirun writes ``job_summary.json`` into its Hydra job directory
(``<sweep dir>/<job num>/``); the :class:`SweepSummary` callback, registered in
``conf/config.yaml``, collects them when the sweep ends (whatever the launcher) and
prints and saves ``summary.md`` and ``summary.csv`` in the sweep directory.
"""

import json
import logging
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig

from pipeline.io import save_csv, save_json, save_text

log = logging.getLogger(__name__)

COLUMNS = ("job", "arena", "agent", "seed", "success_rate", "steps", "wall_s", "out_dir")


def write_job_summary(cfg: DictConfig, metrics: dict[str, float]) -> None:
    """In a multirun, note this job's outcome in its Hydra job directory."""
    if not HydraConfig.initialized() or HydraConfig.get().mode != RunMode.MULTIRUN:
        return
    hc = HydraConfig.get()
    save_json(
        Path(hc.runtime.output_dir) / "job_summary.json",
        {
            "job": hc.job.num,
            "arena": cfg.arena.name,
            "agent": cfg.agent.name,
            "seed": int(cfg.seed),
            "success_rate": metrics["eval/success_rate"],
            "steps": int(metrics["train/steps"]),
            "wall_s": metrics["train/wall_s"] + metrics["eval/wall_s"],
            "out_dir": str(cfg.out_dir),
        },
    )


def collect(sweep_dir: Path) -> list[dict[str, Any]]:
    """The job summaries found under ``sweep_dir``, in job order."""
    rows = [json.loads(p.read_text()) for p in sweep_dir.glob("*/job_summary.json")]
    return sorted(rows, key=lambda r: r["job"])


def table(rows: list[dict[str, Any]]) -> str:
    """The summaries as a Markdown table."""
    lines = [
        "| job | arena | agent | seed | success rate | steps | wall s | out_dir |",
        "|---|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['job']} | {r['arena']} | {r['agent']} | {r['seed']} | "
        f"{r['success_rate']:.3f} | {r['steps']:,} | {r['wall_s']:.1f} | {r['out_dir']} |"
        for r in rows
    ]
    return "\n".join(lines)


class SweepSummary(Callback):
    """Print and save the table of a finished sweep."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        """Collect the job summaries of the sweep directory."""
        sweep_dir = Path(config.hydra.sweep.dir)
        rows = collect(sweep_dir)
        if not rows:
            log.warning("sweep %s: no job summaries found", sweep_dir)
            return
        text = table(rows)
        save_text(sweep_dir / "summary.md", text + "\n")
        save_csv(sweep_dir / "summary.csv", [{k: r[k] for k in COLUMNS} for r in rows])
        print(f"\nsweep summary ({len(rows)} jobs, {sweep_dir}):\n{text}", flush=True)
