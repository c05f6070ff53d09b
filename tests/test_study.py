"""The study's wiring: stage configs, ``pipeline.core.paths`` and ``dvc.yaml`` name the same paths.

A stage run by hand reads the study's artefacts by default but writes under ``runs/``: only
``dvc.yaml`` writes the study's artefacts, and it names every ``out_dir``.
"""

import itertools
import shlex
from pathlib import Path

import pytest
import yaml
from support import compose_config

from pipeline.core.config import CONF_DIR
from pipeline.core.paths import (
    ARTIFACTS,
    RUNS,
    extract_dir,
    retrain_dir,
    skill_group,
    train_dir,
    train_group,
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

    with Repo(str(REPO)) as repo:  # the study's stages (hierarchy/dvc.yaml has its own)
        return {
            stage.name: (stage.cmd, [str(o.def_path) for o in stage.outs])
            for stage in repo.index.stages
            if Path(stage.path) == REPO / "dvc.yaml"
        }


def _jobs(stage: str) -> list[dict[str, str]]:
    """The jobs of a stage's multirun: its sweep (``conf/study_jobs/``) over conf/study.yaml."""
    sweep = {"seed": [str(s) for s in STUDY["seeds"]]}
    if stage == "train":
        sweep["agent.name"] = STUDY["agents"]
    if stage == "retrain":
        sweep["rule"] = ["paper", "exit_value"]
    keys = list(sweep)
    return [dict(zip(keys, values, strict=True)) for values in itertools.product(*sweep.values())]


def test_dvc_yaml_runs_a_stage_per_group_of_units_into_the_study_paths(dvc_stages):
    groups = [
        (a, g, k) for a in STUDY["arenas"] for g in STUDY["skill_agents"] for k in STUDY["skills"]
    ]
    expected = {
        **{f"train@{a}": train_group(a) for a in STUDY["arenas"]},
        **{
            f"{stage}@{a}-{g}-{k}": skill_group(stage, a, g, k)
            for stage in ("extract", "retrain", "verify")
            for a, g, k in groups
        },
        "transfer": transfer_dir(),
        "report": Path("reports"),
    }
    assert {name: [str(p)] for name, p in expected.items()} == {
        name: outs for name, (_, outs) in dvc_stages.items()
    }
    for name, (cmd, _) in dvc_stages.items():
        assert cmd.startswith(f"python -m pipeline.stages.{name.split('@')[0]} "), name
        assert f"experiment={STUDY['experiment']}" in cmd, name
        assert "out_dir=" in cmd, name  # never a stage's own default


@pytest.mark.parametrize("stage", ["train", "extract", "retrain", "verify"])
def test_every_unit_of_the_study_is_one_job_inside_its_stages_out(stage, dvc_stages):
    for name, (cmd, (out,)) in dvc_stages.items():
        if not name.startswith(f"{stage}@"):
            continue
        args = shlex.split(cmd)
        assert "--multirun" in args and f"+study_jobs={stage}" in args, name
        if stage != "extract":  # extract's jobs take seconds: one process, no Ray
            assert "hydra/launcher=ray" in args, name
        sweep = next(a.split("=", 1)[1] for a in args if a.startswith("hydra.sweep.dir="))
        assert Path(sweep).parts[0] == str(RUNS), name  # job logs: not a DVC output
        template = dict(a.split("=", 1) for a in args if "=" in a)["out_dir"]
        arena, agent, skill = (name.split("@")[1].split("-") + ["", ""])[:3]
        jobs = _jobs(stage)
        got = [Path(_fill(template, job)) for job in jobs]
        assert got == [_job_dir(stage, arena, agent, skill, job) for job in jobs], name
        if stage == "verify":  # each unit's noise floor: pi_M of its floor seed
            reference = dict(a.split("=", 1) for a in args if "=" in a)["reference_train_dir"]
            assert [
                Path(_fill(reference, {"reference_seed": str(u["floor"])})) for u in STUDY["units"]
            ] == [train_dir(arena, agent, u["floor"]) for u in STUDY["units"]], name
        assert all(Path(out) in p.parents for p in got), name


def _job_dir(stage: str, arena: str, agent: str, skill: str, job: dict[str, str]) -> Path:
    seed = int(job["seed"])
    if stage == "train":
        return train_dir(arena, job["agent.name"], seed)
    if stage == "retrain":
        return retrain_dir(arena, agent, skill, job["rule"], seed)
    return {"extract": extract_dir, "verify": verify_dir}[stage](arena, agent, skill, seed)


def _fill(template: str, job: dict[str, str]) -> str:
    for key, value in job.items():
        template = template.replace("${" + key + "}", value)
    assert "${" not in template, template
    return template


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


def test_the_study_sweeps_read_conf_study_yaml(monkeypatch):
    from pipeline.core import config

    assert config.study_sweep("seeds") == ",".join(map(str, STUDY["seeds"]))
    assert config.study_sweep("agents") == ",".join(STUDY["agents"])
    assert config.study_sweep("units.seed") == ",".join(str(u["seed"]) for u in STUDY["units"])
    assert [config.unit_floor(u["seed"]) for u in STUDY["units"]] == [
        u["floor"] for u in STUDY["units"]
    ]
    monkeypatch.setattr(config, "_study", lambda: {"seeds": [], "units": [{"seed": 0, "floor": 1}]})
    with pytest.raises(ValueError, match=r"conf/study.yaml: `seeds` must be a non-empty list"):
        config.study_sweep("seeds")
    with pytest.raises(ValueError, match=r"`units` must have one entry with seed 5"):
        config.unit_floor(5)


def test_a_study_sweep_that_conf_study_yaml_cannot_fill_is_one_line_before_hydra(monkeypatch):
    from pipeline.core import config

    assert config.study_jobs_problem(["+study_jobs=train", "arena=obstacles"]) is None
    assert config.study_jobs_problem(["arena=obstacles"]) is None
    assert config.study_jobs_problem(["+study_jobs=trian"]) == (
        "unknown study_jobs 'trian'; known: extract, retrain, train, verify"
    )
    monkeypatch.setattr(config, "_study", lambda: {**STUDY, "units": [{"floor": 1}]})
    assert config.study_jobs_problem(["+study_jobs=train"]) is None  # train reads no units
    assert config.study_jobs_problem(["+study_jobs=verify"]) == (
        "conf/study.yaml: every entry of `units` needs a `seed`"
    )


@pytest.mark.parametrize(
    ("study", "stage", "problem"),
    [
        ({"seeds": [0, 0]}, "train", "`seeds` lists 0 twice"),
        ({"seeds": [0, 1, 0]}, "extract", "`seeds` lists 0 twice"),
        ({"agents": ["dqn", "dqn"]}, "train", "`agents` lists dqn twice"),
        ({"units": [{"seed": 0, "floor": 1}] * 2}, "verify", "`units` lists seed 0 twice"),
    ],
)
def test_a_study_list_that_would_sweep_two_jobs_into_one_out_dir_is_one_line(
    monkeypatch, study, stage, problem
):
    from pipeline.core import config
    from pipeline.runtime import lifecycle

    monkeypatch.setattr(config, "_study", lambda: {**STUDY, **study})
    message = (
        f"conf/study.yaml: {problem}, which would run two jobs into one out_dir: list each once"
    )
    assert config.study_jobs_problem([f"+study_jobs={stage}"]) == message
    argv = ["train", "--multirun", "hydra/launcher=ray", f"+study_jobs={stage}"]
    monkeypatch.setattr("sys.argv", argv)
    started = []
    with pytest.raises(SystemExit) as ended:
        lifecycle.cli(lambda: started.append(1))
    assert str(ended.value) == f"error: {message}" and started == []  # before Hydra
