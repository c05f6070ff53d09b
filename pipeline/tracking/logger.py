"""The run logger: metrics, a stage's outputs and PyTorch models, to one MLflow run."""

from __future__ import annotations

import csv
import json
import math
import os
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pipeline.core.timings import CURVE, TIMING_CURVE, TIMINGS

if TYPE_CHECKING:
    import torch

    from pipeline.tracking.tracker import Tracker


def read_rows(path: Path) -> list[dict[str, str]]:
    """The rows of a CSV file with a header (none if it does not exist)."""
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _finite(value: Any) -> float | None:
    """``value`` as a float if it is a finite number, else None (not logged)."""
    if isinstance(value, (int, float)) or type(value).__module__ == "numpy":
        try:
            x = float(value)
        except (TypeError, ValueError):
            return None
        return float(f"{x:.12g}") if math.isfinite(x) else None  # 0.020128, not ...0007
    return None


def _number(text: Any) -> Any:
    """A CSV cell as a float (``nan`` included), other values unchanged."""
    if isinstance(text, str):
        try:
            return float(text)
        except ValueError:
            return None
    return text


class RunLogger:
    """Logs to one MLflow run through its tracker process; with none (tracking off), nothing.

    Every call is queued to the :class:`~pipeline.tracking.tracker.Tracker` and made there,
    in order, while the job goes on; :func:`~pipeline.tracking.tracked_run` waits for them
    at its end. Files (:meth:`log_artifacts`) are read then too: leave them until it returns.
    """

    def __init__(self, tracker: Tracker | None = None) -> None:
        self._tracker = tracker
        self._last_step = 0
        self._last_ms = 0

    @property
    def enabled(self) -> bool:
        """Whether anything is logged (does not wait for the tracker)."""
        return self._tracker is not None

    @property
    def run_id(self) -> str | None:
        """The MLflow run id, None when tracking is off; waits until the run exists.

        Raises:
            TrackingError: the tracker could not start the run.

        """
        return None if self._tracker is None else self._tracker.run_id

    def _now_ms(self) -> int:
        # strictly increasing, so values logged later win ties at the same step
        self._last_ms = max(int(time.time() * 1000), self._last_ms + 1)
        return self._last_ms

    def _log(self, points: Iterable[tuple[str, Any, int]]) -> None:
        ms = self._now_ms()
        metrics = [
            (key, x, ms, step) for key, value, step in points if (x := _finite(value)) is not None
        ]
        self._call("log_metrics", metrics)  # chunked by MLflow (1000 per request)

    def _call(self, method: str, *args: Any) -> None:
        if self._tracker is not None:
            self._tracker.call(method, *args)

    def log_history(self, history: Iterable[Mapping[str, Any]]) -> None:
        """Log metrics over time: each row has ``step`` and metric values, in a few requests.

        Non-finite values (e.g. ``train/greedy_success_rate`` before the first selection)
        are not logged.

        Raises:
            ValueError: if a row has no ``step``.

        """
        if not self.enabled:
            return
        points = []
        for i, row in enumerate(history):
            if row.get("step") is None or row["step"] == "":
                raise ValueError(f"history row {i} has no 'step': {dict(row)}")
            step = int(float(row["step"]))
            self._last_step = max(self._last_step, step)
            points += [(k, _number(v), step) for k, v in row.items() if k != "step"]
        self._log(points)

    def log_metrics(self, metrics: Mapping[str, Any], step: int | None = None) -> None:
        """Log final metrics at ``step`` (default: the last step of the logged history, or 0).

        Non-finite and non-numeric values are not logged.
        """
        if not self.enabled:
            return
        at = self._last_step if step is None else int(step)
        self._log((k, v, at) for k, v in metrics.items())

    def log_artifacts(self, out_dir: Path | str) -> None:
        """Upload every file under ``out_dir`` (subfolders such as ``.hydra/`` included).

        Raises:
            FileNotFoundError: if ``out_dir`` is not a directory.

        """
        if not self.enabled:
            return
        if not Path(out_dir).is_dir():
            raise FileNotFoundError(f"output directory {out_dir} not found: nothing to upload")
        self._call("log_artifacts", os.path.abspath(out_dir))  # the tracker's cwd may differ

    def log_outputs(
        self, out_dir: Path | str, metrics_file: str | None = "metrics.json"
    ) -> dict[str, Any]:
        """Log what a stage wrote to ``out_dir``; returns the final metrics (``{}``: none).

        The history from ``learning_curve.csv`` (with ``timings.csv``'s columns), the final
        metrics from ``metrics_file`` (flat JSON, at the history's last step; None: no such
        file; with ``timings.json``'s entries) and every file as an artefact
        (:mod:`pipeline.core.timings`). Missing files are skipped. Models are not logged
        here: the agent that trained one logs it with :meth:`log_pytorch_model`.
        """
        if not self.enabled:
            return {}
        out = Path(out_dir)
        history = read_rows(out / CURVE)
        timings = {row["step"]: row for row in read_rows(out / TIMING_CURVE)}
        if history:
            self.log_history([{**timings.get(row["step"], {}), **row} for row in history])
        final = out / metrics_file if metrics_file else None
        metrics = json.loads(final.read_text()) if final is not None and final.is_file() else {}
        if (out / TIMINGS).is_file():
            metrics.update(json.loads((out / TIMINGS).read_text()))
        self.log_metrics(metrics)
        self.log_artifacts(out)
        return metrics

    def set_tags(self, tags: Mapping[str, str]) -> None:
        """Add tags to the run."""
        if tags:
            self._call("set_tags", dict(tags))

    def tag_upstream(self, inputs: Iterable[tuple[str, str, str]]) -> None:
        """Tag ``upstream.<key>``: the latest FINISHED run of ``stage`` that wrote ``path``.

        ``inputs`` holds ``(key, stage, path)``; inputs no finished run wrote get no tag.
        Looked up by the tracker, so the job never opens the store.
        """
        found = [(key, stage, os.path.abspath(str(path))) for key, stage, path in inputs]
        if found:
            self._call("tag_upstream", found)

    def preload(self, modules: Iterable[str]) -> None:
        """Have the tracker import ``modules`` now, for a call at the end that needs them.

        E.g. ``mlflow.pytorch`` and the network's module before :meth:`log_pytorch_model`:
        imported meanwhile, on the other core, instead of while the job waits at its end.
        """
        if modules:
            self._call("preload", list(modules))

    def describe(self, text: str) -> None:
        """The run's description (``mlflow.note.content``), shown in the MLflow runs table."""
        self.set_tags({"mlflow.note.content": text})

    def log_pytorch_model(self, net: torch.nn.Module, name: str, input_example: Any) -> None:
        """Log ``net`` as the MLflow model ``name`` of this run (``mlflow.pytorch.log_model``).

        Pickled (``torch.export`` rejects example batches), with ``torch==<this version>`` as
        its only requirement (MLflow's own inference of them is slow). ``net`` is pickled to
        the tracker now: later changes to it are not logged.

        Args:
            net: the network.
            name: the model's name in the run.
            input_example: a batch of inputs ``net`` accepts (e.g. a NumPy array); MLflow
                infers the model's signature from it and ``net``'s output.

        """
        self._call("log_pytorch_model", net, name, input_example)
