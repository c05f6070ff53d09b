"""Learners from outside the project on the Gymnasium vector env: SB3's DQN and a
CleanRL-style loop that knows nothing but the Gymnasium vector API (and the discretiser)."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import DQN
from stable_baselines3.common.vec_env import VecMonitor

from pipeline.arena.discretise import Discretiser
from pipeline.arena.sb3_vec_env import SB3VecEnv
from pipeline.core.config import load_group


def make_vector(env_id, k, **kwargs):
    return gym.make_vec(env_id, num_envs=k, vectorization_mode="vector_entry_point", **kwargs)


@pytest.fixture
def one_torch_thread():
    """One torch thread, as the project's DQN runs (two spin against each other when busy)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_sb3_dqn_learns_on_the_vector_env_and_bootstraps_from_the_last_observation(
    one_torch_thread,
):
    k, steps = 8, 2000
    rf = {**load_group("rf", "universal"), "max_steps": 40}  # time-outs too
    envs = VecMonitor(SB3VecEnv(make_vector("urf/Obstacles-v0", k, rf=rf)))
    model = DQN("MlpPolicy", envs, learning_starts=400, buffer_size=steps, seed=0, device="cpu")
    model.learn(total_timesteps=steps)
    assert model.num_timesteps >= steps and model._n_updates > 0
    assert len(model.ep_info_buffer) > 0  # VecMonitor saw the episodes end
    buffer = model.replay_buffer  # buffer_size / k rows of k transitions: not full yet
    rows = buffer.pos - 1
    ended = buffer.dones[:rows].astype(bool)
    following = buffer.observations[1 : rows + 1]
    # the next observation of a transition is the following row's observation, except
    # when the episode ended: then it is the episode's last, and the row after is a new start
    same = np.all(buffer.next_observations[:rows] == following, axis=-1)
    assert ended.sum() > 0 and np.array_equal(same, ~ended)
    assert buffer.timeouts[:rows].sum() > 0  # truncations, stored as time-outs
    assert not (buffer.timeouts[:rows].astype(bool) & ~ended).any()
    envs.close()


def test_sb3_vec_env_refuses_a_next_step_vector_env():
    envs = gym.make_vec("urf/Open-v0", num_envs=2, vectorization_mode="sync")
    with pytest.raises(ValueError, match="autoresets in the same step, got AutoresetMode.NEXT"):
        SB3VecEnv(envs)
    envs.close()


def q_learning(env_id, steps, k, seed):
    """Tabular Q-learning, CleanRL style, on the discretised observation of a vector env."""
    agent = load_group("agent", "qlearning")  # the project's settings and discretisation
    envs = make_vector(env_id, k)
    disc = Discretiser.from_agent(agent, envs.single_observation_space.shape[0] - 2)
    q = np.full((disc.n_states, envs.single_action_space.n), float(agent["q_init"]))
    rng = np.random.default_rng(seed)
    obs, _ = envs.reset(seed=seed)
    ticks = steps // k
    for t in range(ticks):
        frac = t / ticks
        epsilon = agent["epsilon_start"] + (agent["epsilon_end"] - agent["epsilon_start"]) * frac
        alpha = agent["alpha_start"] + (agent["alpha_end"] - agent["alpha_start"]) * frac
        s = disc(obs)
        explore = rng.random(k) < epsilon
        actions = np.where(explore, rng.integers(0, q.shape[1], k), q[s].argmax(1))
        obs, rewards, terminated, truncated, infos = envs.step(actions)
        reached = obs.copy()  # same-step autoreset: an ended episode's last observation
        if "final_obs" in infos:
            reached[infos["_final_obs"]] = np.stack(infos["final_obs"][infos["_final_obs"]])
        target = rewards + agent["gamma"] * q[disc(reached)].max(1) * ~terminated
        flat = s * q.shape[1] + actions  # copies that share an (s, a) update it by their mean
        td = np.bincount(flat, target - q.reshape(-1)[flat], minlength=q.size)
        count = np.bincount(flat, minlength=q.size)
        q.reshape(-1)[count > 0] += alpha * td[count > 0] / count[count > 0]
    envs.close()
    return q, disc


def greedy_success(env_id, q, disc, starts, seed):
    """Share of ``starts`` episodes (one per copy) the greedy policy ends at the light."""
    envs = make_vector(env_id, starts)
    obs, _ = envs.reset(seed=seed)
    ended, success = np.zeros(starts, bool), np.zeros(starts, bool)
    while not ended.all():
        obs, rewards, terminated, truncated, _ = envs.step(q[disc(obs)].argmax(1))
        first = (terminated | truncated) & ~ended
        success |= first & (rewards == 100.0)
        ended |= first
    envs.close()
    return success.mean()


@pytest.mark.slow
def test_a_cleanrl_style_q_learner_learns_obstacles_through_the_vector_api():
    q, disc = q_learning("urf/Obstacles-v0", steps=300_000, k=64, seed=0)
    assert greedy_success("urf/Obstacles-v0", q, disc, starts=200, seed=10_000) >= 0.95
    untrained = np.full_like(q, 20.0)  # all ties: always straight ahead
    assert greedy_success("urf/Obstacles-v0", untrained, disc, starts=200, seed=10_000) < 0.5
