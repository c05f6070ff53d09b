"""The study's wiring: stage configs, ``pipeline.study`` and ``dvc.yaml`` name the same paths.

A stage run by hand reads the study's artefacts by default but writes under ``runs/``: only
``dvc.yaml`` writes the study's artefacts, and it names every ``out_dir``.
"""

import shlex
from pathlib import Path

import pytest
import yaml
from support import compose_config

from pipeline.config import CONF_DIR
from pipeline.study import (
    ARTIFACTS,
    RUNS,
    extract_dir,
    retrain_dir,
    train_dir,
    transfer_dir,
    verify_dir,
)

REPO = CONF_DIR.parent
STUDY = yaml.safe_load((CONF_DIR / "study.yaml").read_text())
CASE = ("wall_hole", "qlearning", "near_obstacle", 3)  # arena, agent, skill, seed


def _overrides(arena: str, agent: str, skill: str, seed: int, *more: str) -> list[str]:
    return [f"arena={arena}", f"agent={agent}", f"skill={skill}", f"seed={seed}", *more]


def test_stage_configs_read_the_study_paths_and_write_outside_them():
    arena, agent, skill, seed = CASE
    train = compose_config(f"arena={arena}", f"agent={agent}", f"seed={seed}")
    extract = compose_config(*_overrides(*CASE), config_name="extract")
    retrain = compose_config(*_overrides(*CASE, "rule=paper"), config_name="retrain")
    verify = compose_config(*_overrides(*CASE), config_name="verify")
    transfer = compose_config(config_name="transfer")
    report = compose_config(config_name="report")

    # the inputs: the study's artefacts
    assert Path(extract.train_dir) == train_dir(arena, agent, seed)
    assert Path(retrain.extract_dir) == extract_dir(arena, agent, skill, seed)
    assert Path(verify.train_dir) == train_dir(arena, agent, seed)
    assert Path(verify.extract_dir) == extract_dir(arena, agent, skill, seed)
    assert {rule: Path(d) for rule, d in verify.retrain_dirs.items()} == {
        rule: retrain_dir(arena, agent, skill, rule, seed) for rule in ("paper", "exit_value")
    }
    assert Path(transfer.artifacts) == Path(report.artifacts) == ARTIFACTS
    # the outputs: the same layout under runs/, never the study's own
    assert Path(train.out_dir) == train_dir(arena, agent, seed, RUNS)
    assert Path(extract.out_dir) == extract_dir(arena, agent, skill, seed, RUNS)
    assert Path(retrain.out_dir) == retrain_dir(arena, agent, skill, "paper", seed, RUNS)
    assert Path(verify.out_dir) == verify_dir(arena, agent, skill, seed, RUNS)
    assert Path(transfer.out_dir) == transfer_dir(RUNS)
    assert Path(report.out_dir) == RUNS / "report"


@pytest.fixture(scope="module")
def dvc_stages():
    from dvc.repo import Repo

    with Repo(str(REPO)) as repo:
        return {
            stage.name: (stage.cmd, [str(o.def_path) for o in stage.outs])
            for stage in repo.index.stages
        }


def test_dvc_yaml_runs_every_case_of_the_study_into_the_study_paths(dvc_stages):
    seeds = STUDY["seeds"]
    runs = [(a, g, s) for a in STUDY["arenas"] for g in STUDY["agents"] for s in seeds]
    cases = [
        (a, g, k, s)
        for a in STUDY["arenas"]
        for g in STUDY["skill_agents"]
        for k in STUDY["skills"]
        for s in seeds
    ]
    expected = {
        **{f"train@{a}-{g}-{s}": train_dir(a, g, s) for a, g, s in runs},
        **{f"extract@{a}-{g}-{k}-{s}": extract_dir(a, g, k, s) for a, g, k, s in cases},
        **{
            f"retrain@{a}-{g}-{k}-{s}": [
                retrain_dir(a, g, k, r, s) for r in ("paper", "exit_value")
            ]
            for a, g, k, s in cases
        },
        **{
            f"verify@{a}-{g}-{k}-unit{i}": verify_dir(a, g, k, u["seed"])
            for a, g, k, _ in cases[:: len(seeds)]
            for i, u in enumerate(STUDY["units"])
        },
        "transfer": transfer_dir(),
        "report": Path("reports"),
    }
    assert {
        name: [str(p) for p in (paths if isinstance(paths, list) else [paths])]
        for name, paths in expected.items()
    } == {name: outs for name, (_, outs) in dvc_stages.items()}
    for name, (cmd, outs) in dvc_stages.items():
        assert cmd.startswith(f"python -m pipeline.stages.{name.split('@')[0]} "), name
        assert f"experiment={STUDY['experiment']}" in cmd, name
        assert out_dirs(cmd) == outs, name  # never a stage's own default


def out_dirs(cmd: str) -> list[str]:
    """The ``out_dir`` of each job of a stage's command (a multirun: one per ``rule``)."""
    args = dict(a.split("=", 1) for a in shlex.split(cmd) if "=" in a)
    rules = args["rule"].split(",") if "--multirun" in cmd else [None]
    return [args["out_dir"].replace("${rule}", r) if r else args["out_dir"] for r in rules]


def test_retrain_runs_both_exit_rules_of_a_unit_as_ray_tasks_outside_the_study_paths(dvc_stages):
    for name, (cmd, _) in dvc_stages.items():
        if name.startswith("retrain@"):
            args = shlex.split(cmd)
            assert "--multirun" in args and "hydra/launcher=ray" in args, name
            assert "rule=paper,exit_value" in args, name
            sweep = next(a.split("=", 1)[1] for a in args if a.startswith("hydra.sweep.dir="))
            assert Path(sweep).parts[0] == str(RUNS), name  # job logs: not a DVC output


def test_every_seed_is_a_unit_once_with_the_floor_of_another_seed():
    assert [u["seed"] for u in STUDY["units"]] == STUDY["seeds"]
    assert all(u["floor"] in STUDY["seeds"] and u["floor"] != u["seed"] for u in STUDY["units"])
    assert STUDY["seed"] in STUDY["seeds"]  # the tables' seed is one of the study's


@pytest.mark.parametrize("name", ["config", "extract", "retrain", "verify", "transfer", "report"])
def test_the_smoke_experiment_shrinks_every_stage_and_keeps_its_own_settings(name):
    full = compose_config("experiment=full", config_name=name)
    smoke = compose_config("experiment=smoke", config_name=name)

    assert (full.tracking.experiment, smoke.tracking.experiment) == ("urf-study", "urf-smoke")
    if "arena" in full:  # the stages that learn or evaluate in an arena
        assert smoke.agent.total_steps < full.agent.total_steps
        assert smoke.agent.select_episodes == full.agent.select_episodes
        assert smoke.agent.select_by == full.agent.select_by  # retrain scores by return in M'
    if "eval" in full:
        assert smoke.eval.episodes < full.eval.episodes
