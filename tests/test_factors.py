"""Hypothesis 2 factor by factor: the plans of stage jobs, the runner, the command's refusals."""

import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.factors import cli
from pipeline.factors.jobs import Job, floors, run_waves
from pipeline.factors.settings import load_settings


def settings(tmp_path, *more):
    return load_settings(
        overrides=[f"study_dir={tmp_path}/study", f"out_dir={tmp_path}/out", *more]
    )


def test_each_unit_is_floored_by_the_next_seed_of_its_list():
    assert floors([0, 1, 2, 3, 4]) == {0: 1, 1: 2, 2: 3, 3: 4, 4: 0}
    assert floors([0, 1, 2]) == {0: 1, 1: 2, 2: 0}  # the study's units (conf/study.yaml)


def test_the_new_rule_trains_and_extracts_only_the_seeds_the_study_lacks(tmp_path):
    s = settings(tmp_path, "agents=[qlearning]", "arenas=[corridor]")
    train, extract, retrain, verify = cli.return_to_go_waves(
        s, s.root("return_to_go"), ["qlearning"]
    )
    assert [j.out_dir.name for j in train] == ["qlearning-seed3", "qlearning-seed4"]
    assert all(str(j.out_dir).startswith(str(s.extra_seeds)) for j in train)
    assert [j.out_dir.name for j in extract] == ["seed3", "seed4"]
    assert [j.out_dir.name for j in retrain] == [f"return_to_go-seed{k}" for k in range(5)]
    args = {j.out_dir.name: dict(a.split("=", 1) for a in j.args if "=" in a) for j in verify}
    assert all("~retrain_dirs" in j.args for j in verify)  # the study's rules are not merged in
    assert args["seed0"]["train_dir"].startswith(f"{tmp_path}/study/")  # the study's pi_M
    assert args["seed4"]["reference_seed"] == "0" and args["seed2"]["reference_seed"] == "3"
    assert args["seed3"]["reference_train_dir"].startswith(str(s.extra_seeds))
    assert "return_to_go:" in args["seed1"]["+retrain_dirs"]  # the only rule (~retrain_dirs)


def test_the_budget_and_resolution_factors_change_only_their_own_agents(tmp_path):
    s = settings(tmp_path)
    assert cli.agents_of(s, "resolution") == ["qlearning"]
    assert cli.agents_of(s, "budget4") == ["qlearning"]
    waves = cli.resolution_waves(s, s.root("resolution"), ["qlearning"])
    assert [w[0].stage for w in waves] == ["train", "extract", "retrain", "verify"]
    assert all("agent.angle_bins=16" in j.args for w in waves for j in w)
    retrain = cli.budget_waves(s, s.root("budget4"), ["qlearning"])[0]
    assert all("agent.total_steps=4000000" in j.args for j in retrain)
    assert {j.out_dir.name.split("-")[0] for j in retrain} == {"exit_value"}


def test_a_done_job_is_not_run_again_and_a_failed_one_is_named(tmp_path):
    done = Job("train", ("arena=nowhere",), tmp_path / "done")
    done.out_dir.mkdir()
    (done.out_dir / "metrics.json").write_text("{}")
    run_waves([[done]], 2, tmp_path / "logs")  # would fail if it ran: arena nowhere
    bad = Job(
        "extract",
        ("arena=corridor", f"train_dir={tmp_path}/none", "tracking=off"),
        tmp_path / "bad",
    )
    with pytest.raises(RuntimeError, match=r"extract -> .*bad failed .*bad\.log\): error: .*none"):
        run_waves([[bad], [done]], 2, tmp_path / "logs")
    assert not bad.out_dir.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["factors=[everything]"], "error: unknown factor 'everything': factors are calibrate,"),
        (["arenas=[atlantis]"], "error: unknown arena 'atlantis': conf/arena/ has"),
        (["seeds=[0]"], "error: seeds needs two or more distinct seeds"),
        ([], "is missing: run the study first (dvc repro) or set study_dir"),
    ],
)
def test_bad_settings_or_a_missing_study_are_one_line_before_any_work(tmp_path, args, message):
    paths = [f"study_dir={tmp_path}/none", f"out_dir={tmp_path}/out", f"report_dir={tmp_path}/rep"]
    with pytest.raises(SystemExit) as stopped:
        cli.main([*paths, *args])
    assert message in str(stopped.value.code) and "\n" not in str(stopped.value.code)
    assert not Path(tmp_path, "out").exists() and not Path(tmp_path, "rep").exists()


def test_the_command_line_refuses_in_one_line_too(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "pipeline.factors", "factors=[everything]"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )  # fmt: skip
    last = done.stderr.strip().splitlines()[-1]
    assert done.returncode == 1 and last.startswith("error: unknown factor")
    assert "Traceback" not in done.stderr and not any(tmp_path.iterdir())
