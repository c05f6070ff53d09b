"""The optimal-environment search: design jobs, the Optuna sweep over a family, its report."""

import json

import optuna
import pytest
import yaml
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf
from support import run_module

from pipeline.arena.layout import parse_layout
from pipeline.core.io import load_json
from pipeline.design.candidate import OBJECTIVE, UNUSABLE
from pipeline.design.family import load_family, param_space
from pipeline.design.report import trial_dirs
from pipeline.design.search import load_study, suggest_layout

TINY = [
    "suite=smoke",
    "agent.total_steps=2000",
    "copies=8",
    "eval.episodes=4",
    "eval.trajectories=2",
    "agent.select_episodes=0",
]


def test_a_parameter_out_of_its_range_is_refused_in_one_line_before_any_work(tmp_path):
    proc = run_module("pipeline.stages.design", "layout.count=20", "tracking=off", cwd=tmp_path)
    assert proc.returncode == 1
    assert proc.stderr.endswith("error: family obstacles: count=20 must be an integer in [0, 14]\n")
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "runs" / "design" / "obstacles-heldout-qlearning-seed0").exists()
    assert not list(tmp_path.rglob("*.npz"))  # nothing trained


@pytest.mark.parametrize("family", ["obstacles", "wall_hole"])
def test_the_search_space_is_the_familys_ranges(family):
    trial = optuna.create_study().ask()
    suggest_layout(OmegaConf.create({"family": family}), trial)
    space = param_space(load_family(family))
    assert set(trial.distributions) == {f"layout.{name}" for name in space}
    for name, p in space.items():
        d = trial.distributions[f"layout.{name}"]
        assert (d.low, d.high) == (p.low, p.high)
        assert isinstance(trial.params[f"layout.{name}"], int) == p.integer


@pytest.mark.slow
def test_a_sweep_with_optuna_and_ray_writes_a_designed_arena_that_trains(tmp_path):
    sweep = tmp_path / "sweep"
    proc = run_module(
        "pipeline.stages.design",
        "-m",
        *TINY,
        "hydra.sweeper.n_trials=2",
        "+hydra.launcher.ray.init.num_cpus=2",
        f"hydra.sweep.dir={sweep}",
        f"tracking.uri=sqlite:///{tmp_path}/mlflow.db",
        "compare=[obstacles]",
        cwd=tmp_path,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]

    # the study is stored: 2 trials, the best one the report's
    study = load_study(f"sqlite:///{sweep}/optuna.db", "design-obstacles-smoke")
    assert [t.state.name for t in study.trials] == ["COMPLETE", "COMPLETE"]
    # TPE's first proposal (seed 0) has more cylinders than lattice sites: it scores 0
    assert study.trials[0].value == UNUSABLE and not (sweep / "0" / "design").exists()
    report = json.loads((sweep / "design_report.json").read_text())
    assert {r["arena"] for r in report["rows"]} == {"designed-smoke", "obstacles"}
    assert (sweep / "history.png").is_file() and (sweep / "design_report.md").is_file()

    # the report again, from the sweep directory alone, at a fresh training seed
    again = run_module("pipeline.stages.design_report", str(sweep), "--seeds", "1", cwd=tmp_path)
    assert again.returncode == 0, again.stderr[-3000:]
    rows = json.loads((sweep / "design_report-smoke-seeds1.json").read_text())["rows"]
    assert [r["seeds"] for r in rows] == [[1], [1]]
    assert (sweep / "compare" / "obstacles-seed1" / "q_table.npz").is_file()

    # every trial that ran is one MLflow run under the search's parent
    client = MlflowClient(f"sqlite:///{tmp_path}/mlflow.db")
    runs = client.search_runs([client.get_experiment_by_name("urf-study").experiment_id])
    children = [r for r in runs if r.data.tags.get("is_parent") != "true"]
    trained = [load_json(d / "metrics.json")[OBJECTIVE] for d in trial_dirs(sweep)]
    assert len(children) == len(trained) >= 1
    assert {r.data.tags["stage"] for r in children} == {"design"}
    assert len({r.data.tags["mlflow.parentRunId"] for r in children}) == 1
    assert sorted(r.data.metrics[OBJECTIVE] for r in children) == sorted(trained)
    assert all("arena.png" in {a.path for a in client.list_artifacts(r.info.run_id)}
               for r in children)  # fmt: skip

    # the best layout lies in the sweep directory; promoted into conf/arena it trains
    assert "promote" in proc.stdout and not (tmp_path / "conf").exists()
    promoted = run_module(
        "pipeline.design.family",
        "promote",
        str(sweep / "designed-smoke.yaml"),
        f"--to={tmp_path}/conf/arena",
        cwd=tmp_path,
    )
    assert promoted.returncode == 0, promoted.stderr[-3000:]
    designed = tmp_path / "conf" / "arena" / "designed-smoke.yaml"
    layout = parse_layout(yaml.safe_load(designed.read_text()))
    assert layout.name == "designed-smoke"
    train = run_module(
        "pipeline.stages.train",
        "arena=designed-smoke",
        f"hydra.searchpath=[file://{tmp_path}/conf]",
        "agent.total_steps=2000",
        "arena.copies=4",
        "eval.episodes=4",
        "eval.trajectories=2",
        "agent.select_episodes=0",
        "tracking=off",
        f"out_dir={tmp_path}/train",
        cwd=tmp_path,
    )
    assert train.returncode == 0, train.stderr[-3000:]
    assert (tmp_path / "train" / "q_table.npz").is_file()
