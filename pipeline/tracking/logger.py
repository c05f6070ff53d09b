"""The run logger: metrics, a stage's outputs and PyTorch models, to one MLflow run."""

from __future__ import annotations

import csv
import json
import math
import os
import time
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import torch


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
    """Logs to one MLflow run; with no run (tracking off) every method does nothing.

    Attributes:
        run_id: the MLflow run id, None when tracking is off.

    """

    def __init__(self, client: Any = None, run_id: str | None = None, uri: str = "") -> None:
        self._client = client
        self.run_id = run_id
        self._uri = uri
        self._last_step = 0
        self._last_ms = 0

    @property
    def enabled(self) -> bool:
        """Whether anything is logged."""
        return self.run_id is not None

    def _now_ms(self) -> int:
        # strictly increasing, so values logged later win ties at the same step
        self._last_ms = max(int(time.time() * 1000), self._last_ms + 1)
        return self._last_ms

    def _log(self, points: Iterable[tuple[str, Any, int]]) -> None:
        from mlflow.entities import Metric

        ms = self._now_ms()
        metrics = [
            Metric(key, x, ms, step)
            for key, value, step in points
            if (x := _finite(value)) is not None
        ]
        self._client.log_batch(self.run_id, metrics=metrics)  # chunked by MLflow (1000 per call)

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
        self._client.log_artifacts(self.run_id, str(out_dir))

    def log_outputs(
        self, out_dir: Path | str, metrics_file: str | None = "metrics.json"
    ) -> dict[str, Any]:
        """Log what a stage wrote to ``out_dir``; returns the final metrics (``{}``: none).

        The history from ``learning_curve.csv``, the final metrics from ``metrics_file``
        (flat JSON, at the history's last step; None: no such file) and every file as an
        artefact. Missing files are skipped. Models are not logged here: the agent that
        trained one logs it with :meth:`log_pytorch_model`.
        """
        if not self.enabled:
            return {}
        out = Path(out_dir)
        curve = out / "learning_curve.csv"
        if curve.is_file():
            with curve.open(newline="") as f:
                self.log_history(list(csv.DictReader(f)))
        final = out / metrics_file if metrics_file else None
        metrics = json.loads(final.read_text()) if final is not None and final.is_file() else {}
        self.log_metrics(metrics)
        self.log_artifacts(out)
        return metrics

    def set_tags(self, tags: Mapping[str, str]) -> None:
        """Add tags to the run."""
        if self.enabled:
            from mlflow.entities import RunTag

            self._client.log_batch(self.run_id, tags=[RunTag(k, v) for k, v in tags.items()])

    def describe(self, text: str) -> None:
        """The run's description (``mlflow.note.content``), shown in the MLflow runs table."""
        if self.enabled:
            self._client.set_tag(self.run_id, "mlflow.note.content", text)

    def log_pytorch_model(self, net: torch.nn.Module, name: str, input_example: Any) -> None:
        """Log ``net`` as the MLflow model ``name`` of this run (``mlflow.pytorch.log_model``).

        Pickled (``torch.export`` rejects example batches), with ``torch==<this version>`` as
        its only requirement (MLflow's own inference of them is slow).

        Args:
            net: the network.
            name: the model's name in the run.
            input_example: a batch of inputs ``net`` accepts (e.g. a NumPy array); MLflow
                infers the model's signature from it and ``net``'s output.

        """
        if not self.enabled:
            return
        import mlflow
        import mlflow.pytorch

        with _mlflow_uri(mlflow, self._uri), mlflow.start_run(run_id=self.run_id):
            mlflow.pytorch.log_model(
                net,
                name=name,
                input_example=input_example,
                pip_requirements=[f"torch=={_torch_version()}"],  # no slow inference
                serialization_format="pickle",  # torch.export rejects the example batch
            )


@contextmanager
def _mlflow_uri(mlflow: Any, uri: str) -> Iterator[None]:
    """MLflow's fluent API on ``uri`` for a block, then as it was.

    ``mlflow.set_tracking_uri`` also sets ``MLFLOW_TRACKING_URI`` in this process's
    environment, which ``conf/tracking/local.yaml`` reads: left set, it would send the next
    job of a sweep in this process to this job's store.
    """
    before = os.environ.get("MLFLOW_TRACKING_URI")
    mlflow.set_tracking_uri(uri)
    try:
        yield
    finally:
        mlflow.set_tracking_uri(before)  # None unsets the variable again


def _torch_version() -> str:
    import torch

    return torch.__version__.split("+")[0]
