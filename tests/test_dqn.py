"""The DQN agent: TorchRL env specs, train-stage smoke runs, determinism, resume, bad config."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from support import TINY_DQN, check_train_outputs, compose_config
from tensordict import TensorDict
from test_train_stage import forked_cli
from torchrl.envs.utils import check_env_specs

from pipeline.agents.dqn.model import NStep, load_dqn_policy, save_q_net
from pipeline.agents.training import build, eval_starts
from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.evaluate import evaluate
from pipeline.arena.torchrl_env import ArenaTorchEnv
from pipeline.core.staging import checkpoint_dir
from pipeline.stages.train import run

REPO = Path(__file__).resolve().parents[1]
ARENAS = ["obstacles", "wall_hole", "corridor", "open"]
TINY = [
    *TINY_DQN,
    "tracking=off",
    "arena.copies=8",
    "agent.select_every_steps=1024",
    "agent.select_episodes=8",
    "eval.episodes=16",
    "eval.trajectories=4",
]


@pytest.mark.parametrize("arena", ARENAS)
def test_torchrl_env_passes_check_env_specs(arena):
    env = ArenaTorchEnv(make_arena_batch(arena, copies=4), seed=0)
    try:
        check_env_specs(env, seed=0)
        rollout = env.rollout(600, break_when_any_done=False)  # past max_steps: resets happen
        assert rollout["next", "done"].any()
        obs = rollout["next", "observation"]
        assert obs.shape == (4, 600, 11) and obs.abs().max() <= 1.5
    finally:
        env.close()


def test_partial_reset_restarts_only_the_finished_copies():
    env = ArenaTorchEnv(make_arena_batch("open", copies=4), seed=1)
    try:
        env.reset()
        env.rand_step()
        before = env.arena.pose.copy()
        mask = torch.tensor([True, False, False, True])
        env.reset(env.full_done_spec.zero().update({"_reset": mask.unsqueeze(-1)}))
        after = env.arena.pose
        assert np.array_equal(before[1:3], after[1:3])
        assert not np.allclose(before[[0, 3]], after[[0, 3]])
        assert list(env.arena.t) == [0, 1, 1, 0]
    finally:
        env.close()


def test_n_step_windows_that_reach_an_episode_end_do_not_bootstrap():
    # one copy, 6 ticks; the episode ends (at the light) at t=3, a new one starts at t=4
    done = torch.tensor([[0, 0, 0, 1, 0, 0]], dtype=torch.bool).unsqueeze(-1)
    reward = torch.tensor([[0.0, 0.0, 0.0, 100.0, 0.0, 0.0]]).unsqueeze(-1)
    data = TensorDict(
        {
            "observation": torch.arange(6.0).reshape(1, 6, 1),
            "next": {
                "observation": torch.arange(1.0, 7.0).reshape(1, 6, 1),
                "reward": reward,
                "done": done,
                "terminated": done.clone(),
            },
        },
        batch_size=[1, 6],
    )
    out = NStep(0.5, 3)(data)
    assert out["steps_to_next_obs"].squeeze(-1).tolist() == [[3, 3, 2, 1, 2, 1]]
    assert out["next", "observation"].squeeze(-1).tolist() == [[3.0, 4.0, 4.0, 4.0, 6.0, 6.0]]
    assert out["next", "reward"].squeeze(-1).tolist() == [[0.0, 25.0, 50.0, 100.0, 0.0, 0.0]]
    # windows ending on the terminal step are terminal; the first ends at t=2 (not terminal)
    terminated = out["next", "terminated"].squeeze(-1).tolist()
    assert terminated == [[False, True, True, True, False, False]]
    assert out["next", "done"].squeeze(-1).tolist() == done.squeeze(-1).tolist()


def test_train_stage_writes_every_artefact_and_the_loader_reproduces_eval(tmp_path):
    cfg = compose_config("arena=corridor", f"out_dir={tmp_path}", *TINY)
    keys = ("perf/grad_steps_per_s", "train/grad_steps", "train/replay_size")
    saved = check_train_outputs(tmp_path, run(cfg), "q_net.pt", keys)
    assert not (tmp_path / "checkpoint.pt").exists() and not checkpoint_dir(tmp_path).exists()
    assert saved["train/steps"] == 2048 and saved["eval/episodes"] == 16
    # 4 gradient steps per batch of 64 frames, from the 4th batch (256 frames stored) on
    assert saved["train/grad_steps"] == 29 * 4
    meta = torch.load(tmp_path / "q_net.pt", weights_only=True)["meta"]
    assert meta["arena"]["name"] == "corridor" and meta["hidden"] == [32, 32]
    assert meta["obs_transform"] == {
        "kind": "scale",
        "k_max": 6.0,
        "sensor_range": 1.0,
        "n_sensors": 9,
    }
    policy = load_dqn_policy(tmp_path)
    batch, _, _ = build(cfg)
    try:
        actions = policy(np.zeros((5, 11), np.float32))
        assert actions.shape == (5,) and set(actions) <= {0, 1, 2}
        ev = evaluate(batch, policy, eval_starts(batch, cfg), record=0)
        assert ev.success.mean() == saved["eval/success_rate"]
        assert ev.steps.mean() == saved["eval/mean_steps"]
    finally:
        batch.close()


def q_net_state(path):
    return torch.load(path / "q_net.pt", weights_only=True)["state_dict"]


def test_same_seed_same_numbers(tmp_path):
    a = run(compose_config(f"out_dir={tmp_path}/a", "seed=3", *TINY))
    b = run(compose_config(f"out_dir={tmp_path}/b", "seed=3", *TINY))
    sa, sb = q_net_state(tmp_path / "a"), q_net_state(tmp_path / "b")
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    for key in ("eval/mean_steps", "eval/mean_return", "train/grad_steps", "train/selected_step"):
        assert a[key] == b[key]
    curve_a = (tmp_path / "a/learning_curve.csv").read_text().splitlines()
    curve_b = (tmp_path / "b/learning_curve.csv").read_text().splitlines()
    loss = curve_a[0].split(",").index("train/loss")
    assert [r.split(",")[loss] for r in curve_a] == [r.split(",")[loss] for r in curve_b]


@pytest.mark.slow
def test_a_killed_run_resumes_from_its_checkpoint(tmp_path):
    out = tmp_path / "run"
    args = [*TINY, f"out_dir={out}", "arena=open", "agent.checkpoint.every_steps=512"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "pipeline.stages.train", *args, "agent.total_steps=10000000"],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    saved = checkpoint_dir(out) / "checkpoint.pt"  # beside out_dir: out_dir only ever complete
    try:
        deadline = time.monotonic() + 120
        while not saved.is_file():
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.2)
        time.sleep(1.0)  # a later checkpoint may replace it (atomically)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    ckpt = torch.load(saved, weights_only=False)
    frames = ckpt["state"]["frames"]
    assert frames >= 512 and len(ckpt["history"]) >= 1
    assert not out.exists()  # the killed run's files stayed in its staging directory
    total = frames + 1024
    metrics = run(compose_config(*args, "resume=true", f"agent.total_steps={total}"))
    assert metrics["train/steps"] == total  # the step counter carried on
    assert metrics["train/replay_size"] == total  # ... and so did the replay buffer
    assert metrics["train/grad_steps"] > ckpt["state"]["grad_steps"]
    assert (out / "metrics.json").is_file() and not checkpoint_dir(out).exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith("run")] == ["run"]


def test_resume_without_a_checkpoint_is_refused(tmp_path):
    with pytest.raises(ValueError, match="resume=true but .*checkpoint.pt does not exist"):
        build(compose_config(*TINY, f"out_dir={tmp_path}", "resume=true"))


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("agent.total_steps=-1", r"agent.total_steps must be >= 1, got -1"),
        ("agent.gamma=1.0", r"agent.gamma must be in \[0, 1\)"),
        ("agent.collector.epsilon_end=1.5", r"agent.collector.epsilon_end must be in \[0, 1\]"),
        ("agent.loss.loss_function=huber", r"agent.loss.loss_function must be one of"),
        ("agent.network.hidden=[]", r"agent.network.hidden must list positive layer widths"),
    ],
)
def test_bad_values_are_refused_before_any_work(override, message):
    with pytest.raises(ValueError, match=message):
        build(compose_config("agent=dqn", override))


def test_unknown_key_is_refused_by_the_schema():
    with pytest.raises(Exception) as refused:
        compose_config("agent=dqn", "agent.buffer.sise=10")
    assert "agent.buffer.sise" in f"{refused.value}\n{refused.value.__cause__}"


def test_cli_refuses_a_bad_value_with_one_line(tmp_path):
    proc = forked_cli("agent=dqn", "agent.total_steps=-5", f"out_dir={tmp_path}/x", cwd=tmp_path)
    assert proc.returncode != 0
    assert "error: agent.total_steps must be >= 1, got -5" in proc.stderr
    assert "training" not in proc.stderr and not (tmp_path / "x" / "q_net.pt").exists()


def test_the_dqn_experiment_selects_the_neural_agent():
    cfg = compose_config("experiment=dqn")
    assert cfg.agent.name == "dqn" and cfg.out_dir == "runs/train/obstacles/dqn-seed0"
    assert cfg.agent.loss.n_steps == 3 and cfg.resume is False


# random bytes of these seeds make torch raise UnpicklingError, IndexError, UnicodeDecodeError
# and KeyError (found by trying seeds; IndexError once escaped as a traceback)
@pytest.mark.parametrize("how", ["truncated", 0, 17, 54, 62])
def test_a_damaged_network_is_one_line_naming_it_and_its_stage(tmp_path, how):
    from pipeline.agents.dqn.model import load_q_net, make_qnet, save_q_net

    run_dir = tmp_path / "artifacts" / "train" / "obstacles" / "dqn-seed0"
    run_dir.mkdir(parents=True)
    save_q_net(run_dir / "q_net.pt", make_qnet(11, 3, (8,)), {"n_obs": 11, "n_actions": 3})
    whole = (run_dir / "q_net.pt").read_bytes()
    if how == "truncated":
        damaged = whole[: len(whole) // 2]
    else:
        damaged = np.random.default_rng(how).bytes(len(whole))
    (run_dir / "q_net.pt").write_bytes(damaged)
    with pytest.raises(ValueError) as refused:
        load_q_net(run_dir)
    message = str(refused.value)
    assert message.startswith(f"artefact {run_dir / 'q_net.pt'} is corrupt or truncated")
    assert message.endswith("rerun the train stage") and "\n" not in message


def test_the_same_network_saves_to_the_same_bytes_wherever_it_goes(tmp_path):
    # DVC hashes q_net.pt: a re-run that learns the same network must write the same file
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(3, 4), torch.nn.ReLU(), torch.nn.Linear(4, 2))
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        save_q_net(tmp_path / name / "q_net.pt", net, {"seed": 0})
    assert (tmp_path / "a/q_net.pt").read_bytes() == (tmp_path / "b/q_net.pt").read_bytes()
