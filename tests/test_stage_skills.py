"""extract -> retrain -> verify end to end on a tiny budget, and refused inputs."""

import json
import shutil

import numpy as np
import pytest
from omegaconf import open_dict
from support import TINY_DQN, compose_config, run_forked

from pipeline.core.io import load_npz
from pipeline.stages import extract, retrain, train, verify

TINY_AGENT = [
    "agent.total_steps=4000",
    "arena.copies=8",
    "agent.select_every_steps=2000",
    "agent.select_episodes=8",
]
TINY_EVAL = ["eval.episodes=16"]
TINY_VERIFY = [*TINY_EVAL, "eval.paired=16"]  # paired starts and visits of the H2 measures


def config(name, *overrides):
    return compose_config(*overrides, config_name=name)


def train_config(*overrides):
    cfg = config("config", *overrides)
    if "tracking" in cfg:  # no MLflow run from a test
        with open_dict(cfg):
            cfg.tracking.enabled = False
    return cfg


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A tiny corridor Q-table (the train stage's own artefact)."""
    out = tmp_path_factory.mktemp("train")
    train.run(train_config("arena=corridor", f"out_dir={out}", *TINY_AGENT, *TINY_EVAL))
    return out


def stage_args(**dirs):
    return ["arena=corridor", "arena.copies=8", *[f"{k}={v}" for k, v in dirs.items()]]


@pytest.fixture(scope="module")
def extracted(trained, tmp_path_factory):
    out = tmp_path_factory.mktemp("extract")
    args = stage_args(train_dir=trained, out_dir=out)
    metrics = extract.run(config("extract", *args, "rollout.episodes=24", "rollout.epsilon=0.3"))
    return out, metrics


def test_extract_writes_the_skill_rf(extracted, trained):
    out, metrics = extracted
    for name in ("skill_rf.npz", "experience.npz", "skill_rf.png", "metrics.json"):
        assert (out / name).stat().st_size > 0, name
    meta, rf = load_npz(out / "skill_rf.npz")
    assert meta["skill"] == {"name": "near_obstacle", "sensors": list(range(9)), "threshold": 0.3}
    assert meta["discretisation"]["near"] == 0.3 and meta["arena"]["name"] == "corridor"
    q = load_npz(trained / "q_table.npz")[1]["q"]
    skill = rf["skill"]
    assert np.array_equal(rf["q_exit"][skill], q[skill]) and not rf["q_exit"][~skill].any()
    assert np.allclose(rf["v"], q.max(axis=1))
    # every recorded exit leaves the skill, from a skill state, and is paid by the rule
    s, s_next, done = rf["exit_s"], rf["exit_s_next"], rf["exit_terminated"]
    assert len(s) == metrics["skill/exits"] > 0
    assert skill[s].all() and np.all(done | ~skill[s_next])
    assert np.allclose(rf["exit_reward_paper"], q[s, rf["exit_a"]])
    assert np.allclose(
        rf["exit_reward_exit_value"], rf["exit_r"] + 0.98 * np.where(done, 0, q[s_next].max(1))
    )
    assert rf["exit_count"].sum() == len(s)
    assert json.loads((out / "metrics.json").read_text()) == pytest.approx(metrics)


def retrain_both_rules(extract_dir, tmp_path_factory, name, *agent):
    """Retrain on M' for each rule: ``(dirs, metrics)``, both keyed by rule."""
    dirs, metrics = {}, {}
    for rule in ("paper", "exit_value"):
        out = tmp_path_factory.mktemp(f"{name}-{rule}")
        args = stage_args(extract_dir=extract_dir, out_dir=out)
        cfg = config("retrain", *args, f"rule={rule}", *agent, *TINY_EVAL)
        metrics[rule], dirs[rule] = retrain.run(cfg), out
    return dirs, metrics


@pytest.fixture(scope="module")
def retrained(extracted, tmp_path_factory):
    return retrain_both_rules(extracted[0], tmp_path_factory, "retrain", *TINY_AGENT)


def test_retrain_learns_on_m_prime_for_both_rules(retrained):
    dirs, metrics = retrained
    for rule, out in dirs.items():
        meta, arrays = load_npz(out / "q_skill.npz")
        assert meta["rule"] == rule and arrays["q"].shape == (20480, 3)
        assert metrics[rule]["retrain/steps"] == 4000
        assert 0 < metrics[rule]["retrain/selected_step"] <= 4000  # best return in M'
        assert (out / "learning_curve.csv").is_file() and (out / "metrics.json").is_file()
        # M' episodes are short: they end on leaving the skill
        assert metrics[rule]["retrain/mean_steps"] < 500


def test_table_rules_retrain_on_an_r_prime_measured_by_rollout_and_verify_reads_it(
    trained, extracted, retrained, tmp_path_factory, tmp_path
):
    dirs = dict(retrained[0])
    for rule in ("oracle", "return_to_go"):
        out = tmp_path_factory.mktemp(f"retrain-{rule}")
        args = stage_args(extract_dir=extracted[0], out_dir=out)
        tables = ["tables.episodes=64", "tables.cap=2"]
        metrics = retrain.run(
            config("retrain", *args, f"rule={rule}", *TINY_AGENT, *TINY_EVAL, *tables)
        )
        meta, table = load_npz(out / "exit_table.npz")
        assert meta["rule"] == rule and meta["cells"] == meta["discretisation"]
        assert table["mean"].shape == table["count"].shape == (20480, 3)
        assert table["count"].sum() > 0 and metrics["retrain/steps"] == 4000
        assert load_npz(out / "q_skill.npz")[0]["rule"] == rule
        dirs[rule] = out
    assert np.isnan(load_npz(dirs["oracle"] / "exit_table.npz")[1]["fill"])  # learned elsewhere
    assert float(load_npz(dirs["return_to_go"] / "exit_table.npz")[1]["fill"]) == -1.0
    args = stage_args(
        train_dir=trained,
        extract_dir=extracted[0],
        out_dir=tmp_path,
        **{f"retrain_dirs.{rule}": d for rule, d in retrained[0].items()},
    )
    more = [f"+retrain_dirs.{rule}={dirs[rule]}" for rule in ("oracle", "return_to_go")]
    metrics = verify.run(config("verify", *args, *more, *TINY_VERIFY))
    table = (tmp_path / "verify.md").read_text()
    for rule in ("paper", "exit_value", "oracle", "return_to_go"):
        assert f"| {rule} |" in table and 0 <= metrics[f"skill/{rule}/composite_success"] <= 1


def test_an_unknown_rule_is_refused_naming_the_known_ones(extracted, tmp_path):
    args = stage_args(extract_dir=extracted[0], out_dir=tmp_path / "x")
    with pytest.raises(ValueError, match="rule must be one of"):
        retrain.run(config("retrain", *args, "rule=optimistic"))
    assert not (tmp_path / "x").exists()


def test_verify_writes_the_table(trained, extracted, retrained, tmp_path):
    dirs, _ = retrained
    args = stage_args(
        train_dir=trained,
        extract_dir=extracted[0],
        out_dir=tmp_path,
        **{f"retrain_dirs.{rule}": d for rule, d in dirs.items()},
    )
    metrics = verify.run(config("verify", *args, *TINY_VERIFY))
    assert json.loads((tmp_path / "verify.json").read_text()).keys() == metrics.keys()
    table = (tmp_path / "verify.md").read_text()
    assert "| paper |" in table and "| exit_value |" in table
    for rule in ("paper", "exit_value"):
        for key in ("agreement_uniform", "agreement_visited", "composite_success"):
            assert 0 <= metrics[f"skill/{rule}/{key}"] <= 1
        # solved exactly on the estimated model, exit_value keeps the policy everywhere
    assert metrics["skill/exact/exit_value/agreement_uniform"] == 1.0
    assert metrics["skill/exact/exit_value/agreement_visited"] == 1.0
    assert 0 <= metrics["skill/exact/stochastic_pairs"] <= 1
    assert metrics["skill/pi_m_success"] == pytest.approx(
        json.loads((trained / "metrics.json").read_text())["eval/success_rate"]
    )


def test_verify_measures_pi_m_prime_and_the_floor_against_the_simulator(
    trained, extracted, retrained, tmp_path_factory, tmp_path
):
    """One-step losses on pi_M's skill visits and the paired composite, per rule and floor."""
    other = tmp_path_factory.mktemp("train-seed1")
    train.run(train_config("arena=corridor", "seed=1", f"out_dir={other}", *TINY_AGENT, *TINY_EVAL))
    dirs, _ = retrained
    args = stage_args(
        train_dir=trained,
        extract_dir=extracted[0],
        out_dir=tmp_path,
        reference_train_dir=other,
        reference_seed=1,
        **{f"retrain_dirs.{rule}": d for rule, d in dirs.items()},
    )
    metrics = verify.run(config("verify", *args, *TINY_VERIFY))
    meta, h2 = load_npz(tmp_path / "h2.npz")
    assert meta == {"seed": 0, "arena": "corridor"} and len(h2["starts"]) == 16
    for name in ("paper", "exit_value", "floor"):
        assert 0 <= metrics[f"skill/{name}/t5"] <= 1 - metrics[f"skill/{name}/a1"] + 1e-12
        loss = h2[f"loss_{name}"]
        # the loss is Q(pose, pi_M) - Q(pose, pi) of the rolled-out Q^{pi_M}
        q, ref, mine = h2["visit_q"], h2["visit_pi_m"], h2[f"visit_{name}"]
        assert np.array_equal(loss, q[np.arange(len(q)), ref] - q[np.arange(len(q)), mine])
        d = h2[f"success_{name}"].astype(float) - h2["success_pi_m"]
        assert metrics[f"skill/{name}/d_success"] == pytest.approx(d.mean())
        assert 0 <= metrics[f"skill/{name}/mcnemar_p"] <= 1
    mixed = stage_args(
        train_dir=other,  # pi_M of seed 1, the rest of seed 0
        extract_dir=extracted[0],
        out_dir=tmp_path / "mixed",
        **{f"retrain_dirs.{rule}": d for rule, d in dirs.items()},
    )
    with pytest.raises(ValueError, match=r"q_table.npz was made with another seed: 1 there, 0"):
        verify.run(config("verify", *mixed, *TINY_VERIFY))
    assert not (tmp_path / "mixed").exists()


def test_verify_refuses_a_retrain_of_another_rule(trained, extracted, retrained, tmp_path):
    dirs, _ = retrained
    args = stage_args(
        train_dir=trained,
        extract_dir=extracted[0],
        out_dir=tmp_path,
        **{"retrain_dirs.paper": dirs["exit_value"], "retrain_dirs.exit_value": dirs["paper"]},
    )
    with pytest.raises(ValueError, match="retrained with rule 'exit_value', listed as 'paper'"):
        verify.run(config("verify", *args))


def test_extract_refuses_a_q_table_of_another_arena(trained, tmp_path):
    cfg = config("extract", "arena=obstacles", f"train_dir={trained}", f"out_dir={tmp_path}/x")
    with pytest.raises(ValueError, match="belongs to arena 'corridor', but arena=obstacles"):
        extract.run(cfg)
    assert not (tmp_path / "x").exists()


def test_extract_refuses_a_q_table_of_another_discretisation(trained, tmp_path):
    args = stage_args(train_dir=trained, out_dir=tmp_path / "x")
    cfg = config("extract", *args, "agent.near=0.25", "skill.threshold=0.25")
    with pytest.raises(ValueError, match=r"another discretisation \(differs in near\)"):
        extract.run(cfg)


def test_retrain_refuses_an_extract_of_another_skill(extracted, tmp_path):
    args = stage_args(extract_dir=extracted[0], out_dir=tmp_path / "x")
    with pytest.raises(ValueError, match=r"another skill \(differs in name, sensors\)"):
        retrain.run(config("retrain", *args, "skill=obstacle_ahead"))


def cli(stage, *args, cwd):
    """``python -m pipeline.stages.<stage> <args>``, forked from a process that imported it.

    (support.run_forked: the same process, without a fresh Python's seconds of imports.)
    """
    return run_forked(f"pipeline.stages.{stage}", *args, cwd=cwd, timeout=120)


def test_cli_missing_input_is_one_line_before_any_work(tmp_path):
    proc = cli("retrain", f"extract_dir={tmp_path}/nowhere", f"out_dir={tmp_path}/x", cwd=tmp_path)
    assert proc.returncode != 0
    last = proc.stderr.strip().splitlines()[-1]
    assert last == (
        f"error: artefact {tmp_path}/nowhere/skill_rf.npz not found: run the extract stage first"
    )
    assert "retraining" not in proc.stderr and not (tmp_path / "x" / "q_skill.npz").exists()


def test_cli_threshold_off_the_discretisation_is_refused(trained, tmp_path):
    proc = cli(
        "extract",
        f"train_dir={trained}",
        "skill.threshold=0.2",
        f"out_dir={tmp_path}/x",
        cwd=tmp_path,
    )
    assert proc.returncode != 0
    assert "error: skill near_obstacle: threshold 0.2 cannot be expressed" in proc.stderr


def tree(directory):
    """Every path under ``directory`` and its bytes (None: a directory)."""
    return {
        str(p.relative_to(directory)): p.read_bytes() if p.is_file() else None
        for p in sorted(directory.rglob("*"))
    }


@pytest.mark.parametrize(
    ("train_dir", "out_dir", "how"),
    [
        ("t", "t/../t", "is"),
        ("link", "t", "is"),  # a symlink to it
        ("t", "t/inner", "lies inside"),
    ],
)
def test_cli_an_out_dir_on_an_input_is_refused_before_any_work(
    trained, tmp_path, train_dir, out_dir, how
):
    shutil.copytree(trained, tmp_path / "t")
    (tmp_path / "link").symlink_to(tmp_path / "t")
    before = tree(tmp_path)
    inputs = [f"train_dir={tmp_path / train_dir}", f"out_dir={tmp_path / out_dir}"]
    proc = cli(
        "extract", *stage_args(), "tracking=off", "rollout.episodes=24", *inputs, cwd=tmp_path
    )
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == (
        f"error: out_dir {tmp_path / out_dir} {how} train_dir {tmp_path / train_dir}, an input "
        "of the stage: choose an out_dir apart from the stage's inputs"
    )
    assert tree(tmp_path) == before  # q_table.npz and all
    assert "rollouts of pi_M" not in proc.stderr


# --- the neural agent: R' is the frozen network -------------------------------------------


@pytest.fixture(scope="module")
def dqn_trained(tmp_path_factory):
    """A tiny corridor DQN (the train stage's own ``q_net.pt``)."""
    out = tmp_path_factory.mktemp("train-dqn")
    args = ["arena=corridor", "arena.copies=8", f"out_dir={out}", *TINY_DQN, *TINY_EVAL]
    train.run(train_config(*args, "agent.select_episodes=0"))
    return out


@pytest.fixture(scope="module")
def dqn_extracted(dqn_trained, tmp_path_factory):
    out = tmp_path_factory.mktemp("extract-dqn")
    args = stage_args(train_dir=dqn_trained, out_dir=out)
    cfg = config("extract", *args, *TINY_DQN, "rollout.episodes=24", "rollout.epsilon=0.3")
    return out, extract.run(cfg)


def q_of(train_dir):
    """Q_theta of raw observations, in the units of eq. 1, as the train stage saved it."""
    import torch

    from pipeline.agents.dqn.model import load_q_net
    from pipeline.arena.torchrl_env import ObsTransform

    net, meta = load_q_net(train_dir)
    transform = ObsTransform.from_dict(meta["obs_transform"])
    scale = meta["agent"]["loss"]["reward_scale"]
    return lambda obs: net(torch.from_numpy(transform(obs))).detach().numpy() / scale


def test_dqn_extract_freezes_the_network_and_pays_it_on_exits(dqn_extracted, dqn_trained):
    import torch

    out, metrics = dqn_extracted
    for name in ("skill_rf.npz", "q_net.pt", "experience.npz", "skill_rf.png", "metrics.json"):
        assert (out / name).stat().st_size > 0, name
    frozen = torch.load(out / "q_net.pt", weights_only=True)
    trained = torch.load(dqn_trained / "q_net.pt", weights_only=True)
    assert frozen["meta"]["skill"]["name"] == "near_obstacle"
    assert all(torch.equal(frozen["state_dict"][k], v) for k, v in trained["state_dict"].items())
    meta, rf = load_npz(out / "skill_rf.npz")
    assert "discretisation" not in meta and meta["agent"]["name"] == "dqn"
    # every exit is taken from a skill observation and leaves it (or ends M), paid by the rule
    obs, obs_next, done = rf["exit_obs"], rf["exit_obs_next"], rf["exit_terminated"]
    near = lambda o: (o[:, 2:] < 0.3).any(axis=1)  # noqa: E731  (near_obstacle on raw rays)
    assert len(obs) == metrics["skill/exits"] > 0
    assert near(obs).all() and np.all(done | ~near(obs_next))
    q = q_of(dqn_trained)
    paper = q(obs)[np.arange(len(obs)), rf["exit_a"]]
    assert np.allclose(rf["exit_reward_paper"], paper, rtol=1e-5)
    exit_value = rf["exit_r"] + 0.98 * np.where(done, 0, q(obs_next).max(1))
    assert np.allclose(rf["exit_reward_exit_value"], exit_value, rtol=1e-5)
    assert len(rf["starts"]) > 0


@pytest.fixture(scope="module")
def dqn_retrained(dqn_extracted, tmp_path_factory):
    return retrain_both_rules(dqn_extracted[0], tmp_path_factory, "retrain-dqn", *TINY_DQN)


def test_dqn_retrain_trains_a_fresh_network_on_m_prime(dqn_retrained):
    import torch

    dirs, metrics = dqn_retrained
    for rule, out in dirs.items():
        saved = torch.load(out / "q_net.pt", weights_only=True)
        assert saved["meta"]["rule"] == rule and saved["meta"]["skill"]["name"] == "near_obstacle"
        assert metrics[rule]["retrain/steps"] >= 2048
        assert metrics[rule]["retrain/mean_steps"] < 500  # M' ends on leaving the skill
        assert (out / "learning_curve.csv").is_file() and not (out / "q_skill.npz").exists()


def test_dqn_verify_compares_networks_on_skill_observations(
    dqn_trained, dqn_extracted, dqn_retrained, tmp_path
):
    dirs, _ = dqn_retrained
    args = stage_args(
        train_dir=dqn_trained,
        extract_dir=dqn_extracted[0],
        out_dir=tmp_path,
        **{f"retrain_dirs.{rule}": d for rule, d in dirs.items()},
    )
    metrics = verify.run(config("verify", *args, "agent=dqn", *TINY_VERIFY))
    visited = metrics["skill/pi_m_visit_fraction"] > 0
    for rule in ("paper", "exit_value"):
        for key in ("agreement_uniform", "composite_success"):
            assert 0 <= metrics[f"skill/{rule}/{key}"] <= 1
        # NaN exactly when greedy pi_M never enters the skill (a tiny net may not)
        assert (0 <= metrics[f"skill/{rule}/agreement_visited"] <= 1) == visited
    assert not any(k.startswith("skill/exact/") for k in metrics)
    assert metrics["skill/pi_m_success"] == pytest.approx(
        json.loads((dqn_trained / "metrics.json").read_text())["eval/success_rate"]
    )
    assert "no exact-model check" in (tmp_path / "verify.md").read_text()
    assert metrics["skill/observations"] > 0


def test_the_dqns_oracle_r_prime_is_a_table_on_the_tabular_cells_and_verify_pays_it(
    dqn_trained, dqn_extracted, dqn_retrained, tmp_path_factory, tmp_path
):
    out = tmp_path_factory.mktemp("retrain-dqn-oracle")
    args = stage_args(extract_dir=dqn_extracted[0], out_dir=out)
    cfg = config("retrain", *args, "rule=oracle", "tables.cap=2", *TINY_DQN, *TINY_EVAL)
    assert retrain.run(cfg)["retrain/steps"] >= 2048
    meta, table = load_npz(out / "exit_table.npz")
    assert meta["agent"]["name"] == "dqn" and meta["cells"]["angle_bins"] == 8  # qlearning's
    assert table["mean"].shape == (20480, 3) and table["count"].sum() > 0
    verified = stage_args(
        train_dir=dqn_trained, extract_dir=dqn_extracted[0], out_dir=tmp_path,
        **{f"retrain_dirs.{rule}": d for rule, d in dqn_retrained[0].items()},
    )  # fmt: skip
    metrics = verify.run(
        config("verify", *verified, f"+retrain_dirs.oracle={out}", "agent=dqn", *TINY_VERIFY)
    )
    assert 0 <= metrics["skill/oracle/composite_success"] <= 1


def test_agents_do_not_mix(trained, dqn_trained, extracted, tmp_path):
    with pytest.raises(
        FileNotFoundError, match=r"q_net.pt not found: run the train stage with agent=dqn"
    ):
        extract.run(
            config("extract", *stage_args(train_dir=trained, out_dir=tmp_path), "agent=dqn")
        )
    with pytest.raises(FileNotFoundError, match=r"q_table.npz not found"):
        extract.run(config("extract", *stage_args(train_dir=dqn_trained, out_dir=tmp_path)))
    args = stage_args(extract_dir=extracted[0], out_dir=tmp_path / "x")
    with pytest.raises(ValueError, match=r"made with another agent: 'qlearning' there, 'dqn'"):
        retrain.run(config("retrain", *args, "agent=dqn"))
    assert not (tmp_path / "x").exists()


def test_dqn_verify_names_the_missing_retrain(dqn_trained, dqn_extracted, tmp_path):
    args = stage_args(
        train_dir=dqn_trained,
        extract_dir=dqn_extracted[0],
        out_dir=tmp_path / "x",
        **{f"retrain_dirs.{rule}": tmp_path / rule for rule in ("paper", "exit_value")},
    )
    with pytest.raises(
        FileNotFoundError, match=rf"{tmp_path}/paper/q_net.pt not found: run the retrain stage"
    ):
        verify.run(config("verify", *args, "agent=dqn"))
    assert not (tmp_path / "x").exists()


STAGES = ["config", "extract", "retrain", "verify", "transfer", "report"]


@pytest.mark.parametrize("stage", STAGES)
def test_every_stage_config_has_a_schema(stage):
    with pytest.raises(Exception) as refused:
        config(stage, "eval.episodes=abc")
    text = f"{refused.value}\n{refused.value.__cause__}"
    assert "eval.episodes" in text
    assert "'abc' of type 'str' could not be converted to Integer" in text


@pytest.mark.parametrize("stage", STAGES)
def test_keys_no_schema_declares_are_refused_however_added(stage):
    from pipeline.runtime.schema import check_values

    check_values(config(stage))  # the shipped configs declare every key they have
    with pytest.raises(ValueError, match="^eval.episodez: no such key"):
        check_values(config(stage, "+eval.episodez=3"))


@pytest.mark.parametrize("stage", ["extract", "retrain", "verify"])
def test_the_skill_stages_type_their_arena_and_skill(stage):
    for override in ("arena.copies=abc", "skill.threshold=near"):
        with pytest.raises(Exception, match=override.split("=")[0]):
            config(stage, override)
