"""A stage's timings (wall times, throughput), kept apart from its results.

Timings differ from one run to the next while the results are bit for bit the same. A
stage therefore writes its results to ``metrics.json`` and ``learning_curve.csv`` and its
timings beside them, to ``timings.json`` and ``timings.csv``, which ``.dvcignore`` keeps
out of DVC's hashes: a re-run that writes the same policies leaves every stage below it
up to date. MLflow logs both (:meth:`~pipeline.tracking.logger.RunLogger.log_outputs`).
"""

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from pipeline.core.io import load_json, save_csv, save_json

METRICS, CURVE = "metrics.json", "learning_curve.csv"
TIMINGS, TIMING_CURVE = "timings.json", "timings.csv"


def is_timing(key: str) -> bool:
    """Whether a metric measures time or speed (``perf/*``, ``*wall_s``), not a result."""
    return key.startswith("perf/") or key.endswith("wall_s")


def split(metrics: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(results, timings)`` of a flat metrics mapping."""
    results = {k: v for k, v in metrics.items() if not is_timing(k)}
    return results, {k: v for k, v in metrics.items() if is_timing(k)}


def save_metrics(out_dir: str | Path, metrics: Mapping[str, Any]) -> None:
    """``metrics.json`` (the results) and, if there are any, ``timings.json`` (the timings)."""
    results, timings = split(metrics)
    save_json(Path(out_dir) / METRICS, results)
    if timings:
        save_json(Path(out_dir) / TIMINGS, timings)


def load_metrics(out_dir: str | Path) -> dict[str, Any]:
    """The metrics of ``out_dir``: its results, with its timings where they are kept.

    ``timings.json`` is not in DVC's cache, so after a ``dvc checkout`` it may be missing.
    """
    metrics = dict(load_json(Path(out_dir) / METRICS))
    timings = Path(out_dir) / TIMINGS
    return {**metrics, **load_json(timings)} if timings.is_file() else metrics


def save_curve(out_dir: str | Path, history: Sequence[Mapping[str, Any]]) -> None:
    """``learning_curve.csv`` (the results per point) and ``timings.csv`` (``step`` + timings)."""
    results = [split(point)[0] for point in history]
    save_csv(Path(out_dir) / CURVE, results)
    timings = [{"step": point["step"], **split(point)[1]} for point in history]
    if any(len(row) > 1 for row in timings):
        save_csv(Path(out_dir) / TIMING_CURVE, timings)
