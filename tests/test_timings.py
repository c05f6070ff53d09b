"""A stage's timings are kept apart from its results, out of DVC's hashes."""

import json
from pathlib import Path

from pipeline.core.timings import is_timing, load_metrics, save_curve, save_metrics, split

REPO = Path(__file__).resolve().parents[1]
METRICS = {"eval/success_rate": 1.0, "train/wall_s": 36.5, "eval/wall_s": 0.4,
           "perf/steps_per_s": 2700.0, "train/steps": 1e6}  # fmt: skip


def test_wall_times_and_speeds_are_timings_and_nothing_else_is():
    assert [k for k in METRICS if is_timing(k)] == [
        "train/wall_s",
        "eval/wall_s",
        "perf/steps_per_s",
    ]
    assert not is_timing("retrain/mean_return") and is_timing("retrain/wall_s")


def test_metrics_json_holds_the_results_and_timings_json_the_timings(tmp_path):
    save_metrics(tmp_path, METRICS)
    results, timings = split(METRICS)
    assert json.loads((tmp_path / "metrics.json").read_text()) == results
    assert json.loads((tmp_path / "timings.json").read_text()) == timings
    assert load_metrics(tmp_path) == METRICS
    (tmp_path / "timings.json").unlink()  # as after a dvc checkout: not in DVC's cache
    assert load_metrics(tmp_path) == results


def test_results_without_timings_write_no_timings_file(tmp_path):
    save_metrics(tmp_path, {"skill/exits": 3.0})
    assert not (tmp_path / "timings.json").exists()


def test_the_curve_keeps_its_results_and_the_timings_go_beside_it_by_step(tmp_path):
    history = [{"step": 100.0, "train/return": 1.5, "perf/steps_per_s": 900.0},
               {"step": 200.0, "train/return": 2.5, "perf/steps_per_s": 950.0}]  # fmt: skip
    save_curve(tmp_path, history)
    assert (tmp_path / "learning_curve.csv").read_text().splitlines() == [
        "step,train/return",
        "100.0,1.5",
        "200.0,2.5",
    ]
    assert (tmp_path / "timings.csv").read_text().splitlines()[1:] == ["100.0,900.0", "200.0,950.0"]


def test_dvc_ignores_the_timing_files():
    ignored = (REPO / ".dvcignore").read_text().splitlines()
    assert {"timings.json", "timings.csv"} <= set(ignored)
