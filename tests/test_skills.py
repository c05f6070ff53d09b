"""Skills, the skill RF and SkillEnv: predicates vs discretisation, exits on hand-placed poses."""

import numpy as np
import pytest

from pipeline.agents.tabular import greedy_policy
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import make_arena_batch
from pipeline.core.config import load_group
from pipeline.mdp.rules import EXIT_VALUE, PAPER, RULE_NAMES, RULES
from pipeline.skills import RecordingBatch, Skill, SkillEnv, SkillRF, skill_states
from pipeline.skills.experience import behaviour_policy, record_rollouts
from pipeline.skills.h2.checks import (
    agreement_pair,
    composite_policy,
    policy_agreement_pair,
    stochasticity,
)
from pipeline.skills.rf import ObsExits, TabularExits

DISC = Discretiser((0.5, 1.0, 2.0, 3.0), 8, 0.3, 9)
GAMMA = 0.98
UP, DOWN = np.pi / 2, -np.pi / 2


def skill(name: str) -> Skill:
    return Skill.from_dict(load_group("skill", name), 9)


def random_obs(rng, n=20000):
    prox = rng.uniform(0, 1, (n, 9)) ** 3  # many readings below 0.3
    return np.column_stack([rng.uniform(0, 5, n), rng.uniform(-np.pi, np.pi, n), prox]).astype(
        np.float32
    )


@pytest.mark.parametrize("name", ["near_obstacle", "obstacle_ahead"])
def test_tabular_skill_states_are_exactly_the_predicate(name, rng):
    sk = skill(name)
    obs = random_obs(rng)
    mask = skill_states(sk, DISC)
    assert np.array_equal(mask[DISC(obs)], sk.holds(obs))
    assert 0 < mask.sum() < mask.size


def test_obstacle_ahead_is_part_of_near_obstacle():
    ahead, near = (
        skill_states(skill("obstacle_ahead"), DISC),
        skill_states(skill("near_obstacle"), DISC),
    )
    assert np.all(near[ahead]) and near.sum() > ahead.sum()
    assert skill("obstacle_ahead").sensors == (0, 1, 2)


def test_threshold_off_the_discretisation_is_refused():
    sk = Skill("near_obstacle", tuple(range(9)), 0.25)
    with pytest.raises(ValueError, match=r"threshold 0\.25 cannot be expressed.*near=0\.3"):
        skill_states(sk, DISC)


def test_bad_sensor_indices_are_refused():
    with pytest.raises(ValueError, match=r"skill.sensors \[9\] must lie in \[0, 9\)"):
        Skill.from_dict({"name": "x", "sensors": [9], "threshold": 0.3}, 9)
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['treshold'\]"):
        Skill.from_dict({"name": "x", "treshold": 0.3}, 9)
    with pytest.raises(ValueError, match="distinct"):
        Skill.from_dict({"name": "x", "sensors": [1, 1], "threshold": 0.3}, 9)


def test_skill_rf_rules_and_exit_table(rng):
    q = rng.uniform(0, 50, (DISC.n_states, 3))
    mask = skill_states(skill("near_obstacle"), DISC)
    rf = SkillRF.from_q(q, mask, GAMMA)
    s, a = np.array([1, 1, 1, 2]), np.array([0, 0, 0, 2])
    s_next, r = np.array([0, 4, 0, 0]), np.array([0.0, 0.0, 0.0, 100.0])
    term = np.array([False, False, False, True])
    assert np.allclose(PAPER.pay(rf, s, a, r, s_next, term), q[s, a])
    want = np.array([GAMMA * q[0].max(), GAMMA * q[4].max(), GAMMA * q[0].max(), 100.0])
    assert np.allclose(EXIT_VALUE.pay(rf, s, a, r, s_next, term), want)
    mean, count = rf.exit_table(EXIT_VALUE, s, a, r, s_next, term)
    assert count[1, 0] == 3 and count[2, 2] == 1 and count.sum() == 4
    assert mean[1, 0] == pytest.approx(want[:3].mean()) and np.isnan(mean[0, 0])
    assert np.array_equal(
        rf.leaves(np.array([0, 1, 1]), np.array([False, False, True])), [True, False, True]
    )


# Hand-placed poses (see conf/arena/*.yaml): the wall of wall_hole has its lower face at
# y = 1.95 for x in [1.3, 4.0]. Facing away from it (yaw -pi/2), the nearest reading is that
# of the two rear rays (+-160 deg): (1.95 - y) / cos(20 deg) - radius.
def rear_reading(y: float) -> float:
    return (1.95 - y) / np.cos(np.deg2rad(20)) - 0.1


STAY = (2.5, 1.65, DOWN)  # reading 0.219; after one step 0.272: still near
LEAVE = (2.5, 1.593, DOWN)  # reading 0.280; after one step 0.333: the skill is left
# corridor: side walls' faces at x = 1.75 and 2.25, light at (2.0, 3.5), k_min 0.2
LIGHT = (2.0, 3.26, UP)  # light at 0.24; after one step 0.19: reached (terminal in M)


@pytest.fixture(params=RULES, ids=RULE_NAMES)
def rule(request):
    return request.param


@pytest.fixture(params=["tabular", "net"])
def kind(request):
    return request.param


def tabular_exits(seed=0):
    """R' of a random Q-table; and its Q-values of raw observations."""
    q = np.random.default_rng(seed).uniform(1, 50, (DISC.n_states, 3))
    rf = SkillRF.from_q(q, skill_states(skill("near_obstacle"), DISC), GAMMA)
    return TabularExits(rf, DISC), lambda obs: q[DISC(obs)]


def net_exits(seed=0, scale=0.01):
    """R' of a random Q-network (a DQN's); and its Q-values of raw observations in eq. 1 units."""
    import torch

    from pipeline.agents.dqn.model import make_qnet
    from pipeline.agents.dqn.plugin import NetQ
    from pipeline.arena.torchrl_env import ObsTransform

    torch.manual_seed(seed)
    net = make_qnet(11, 3, (16,)).eval()
    transform = ObsTransform(3.0, 1.0, 9)
    agent = {**load_group("agent", "dqn"), "gamma": GAMMA}
    agent["loss"] = {**agent["loss"], "reward_scale": scale}
    pi_m = NetQ(net, {"agent": agent, "obs_transform": transform.to_dict()})

    def q(obs):
        with torch.no_grad():
            return net(torch.as_tensor(np.asarray(obs) / transform.scale, dtype=torch.float32))

    return ObsExits(skill("near_obstacle"), pi_m, 3), lambda o: q(o).numpy() / scale


def make_env(arena, rule, poses, kind="tabular"):
    batch = make_arena_batch(arena, copies=len(poses))
    exits, q = tabular_exits() if kind == "tabular" else net_exits()
    return SkillEnv(batch, exits, rule, np.array(poses)), q


def exit_reward_of(rule, q, obs, a, r, obs_next, terminated):
    """The rules on raw observations: eq. 3 pays Q_M(o, a), exit_value r + gamma V_M(o')."""
    if rule is PAPER:
        return q(obs[None])[0, a]
    return r + (0.0 if terminated else GAMMA * q(obs_next[None])[0].max())


def test_hand_placed_poses_are_where_the_geometry_says():
    assert rear_reading(STAY[1]) < rear_reading(STAY[1] - 0.05) < 0.3
    assert rear_reading(LEAVE[1]) < 0.3 < rear_reading(LEAVE[1] - 0.05)


def test_skill_env_terminates_exactly_on_leaving_with_the_rule_reward(rule, kind):
    env, q = make_env("wall_hole", rule, [STAY, LEAVE], kind)
    try:
        obs = env.reset(np.arange(2), np.array([STAY, LEAVE]))
        assert np.allclose(
            obs[:, 2:].min(axis=1), [rear_reading(STAY[1]), rear_reading(LEAVE[1])], atol=2e-3
        )
        out = env.step(np.array([0, 0]))  # forward, away from the wall
        assert list(out.terminated) == [False, True] and not out.truncated.any()
        assert out.reward[0] == 0.0
        want = exit_reward_of(rule, q, obs[1], 0, 0.0, out.obs[1], False)
        assert want != 0 and out.reward[1] == pytest.approx(want, rel=1e-5)
        assert env.in_skill(out.obs).tolist() == [True, False]
    finally:
        env.close()


def test_skill_env_reaching_the_light_is_an_exit(rule, kind):
    env, q = make_env("corridor", rule, [LIGHT], kind)
    try:
        obs = env.reset(np.array([0]), np.array([LIGHT]))
        out = env.step(np.array([0]))
        assert out.terminated[0] and out.reached[0]
        want = exit_reward_of(rule, q, obs[0], 0, 100.0, out.obs[0], True)
        assert out.reward[0] == pytest.approx(want, rel=1e-5)
        assert rule is PAPER or want == 100.0
    finally:
        env.close()


def test_skill_env_refuses_starts_outside_the_skill():
    env, _ = make_env("wall_hole", PAPER, [STAY])
    try:
        with pytest.raises(ValueError, match=r"pose \(2\.500, 0\.500, -1\.571\) is not in S_skill"):
            env.reset(np.array([0]), np.array([[2.5, 0.5, DOWN]]))
    finally:
        env.close()
    with pytest.raises(ValueError, match="no start pose lies in the skill"):
        make_env("wall_hole", PAPER, [(2.5, 0.5, DOWN)])


def test_skill_env_samples_only_its_pool():
    env, _ = make_env("wall_hole", PAPER, [STAY, LEAVE])
    try:
        starts = env.sample_starts(np.random.default_rng(0), 50)
        assert {tuple(p) for p in starts} <= {STAY, LEAVE}
    finally:
        env.close()


def test_recording_batch_records_live_episodes_only(rng):
    batch = make_arena_batch("obstacles", copies=4)
    try:
        q = rng.uniform(0, 1, (DISC.n_states, 3))
        policy = behaviour_policy(greedy_policy(q, DISC), 3, 0.1, rng)
        exp, ev = record_rollouts(batch, DISC, policy, batch.sample_starts(rng, 6))
    finally:
        batch.close()
    assert len(exp) == ev.steps.sum()  # not one tick of an idle copy
    assert (exp.terminated | exp.truncated).sum() == 6
    assert exp.reached.sum() == ev.success.sum()
    assert np.allclose(np.hypot(*(exp.pose_next - exp.pose)[:, :2].T)[~ev_blocked(exp)], 0.05)
    assert set(np.unique(exp.a)) <= {0, 1, 2}
    assert np.array_equal(DISC(exp.obs), exp.s) and np.array_equal(DISC(exp.obs_next), exp.s_next)
    assert len(RecordingBatch(batch, DISC).experience()) == 0


def ev_blocked(exp):
    return np.all(exp.pose_next[:, :2] == exp.pose[:, :2], axis=1)


def test_composite_policy_switches_on_the_skill():
    mask = skill_states(skill("near_obstacle"), DISC)
    q_m, q_skill = np.zeros((DISC.n_states, 3)), np.zeros((DISC.n_states, 3))
    q_m[:, 1], q_skill[:, 2] = 1.0, 1.0
    obs = np.zeros((2, 11), dtype=np.float32)
    obs[:, 0], obs[:, 2:] = 1.5, 1.0
    obs[1, 3] = 0.1  # one ray near: a skill state
    in_skill = TabularExits(SkillRF.from_q(q_m, mask, GAMMA), DISC).in_skill
    act = composite_policy(in_skill, greedy_policy(q_skill, DISC), greedy_policy(q_m, DISC))
    assert act(obs).tolist() == [1, 2]


def test_policy_agreement_counts_each_observation():
    obs = np.arange(8, dtype=np.float32).reshape(4, 2)
    got = policy_agreement_pair(
        lambda o: (o[:, 0] > 1).astype(int), lambda o: np.ones(len(o), int), obs, obs[[0, 3, 3]]
    )
    assert got == {"agreement_uniform": 0.75, "agreement_visited": pytest.approx(2 / 3)}
    assert np.isnan(policy_agreement_pair(np.sign, np.sign, obs[:0], obs)["agreement_uniform"])


def test_agreement_pair_and_stochasticity():
    q_a = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    q_b = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    got = agreement_pair(q_a, q_b, np.array([0, 1, 1, 2]), np.array([0, 0, 0, 1]))
    assert got == {"agreement_uniform": pytest.approx(2 / 3), "agreement_visited": 0.75}

    class Exp:  # s=0 (skill) a=0 -> 0 or 1: stochastic and mixed; s=1 a=1 -> terminal
        s, a = np.array([0, 0, 1]), np.array([0, 0, 1])
        s_next, terminated = np.array([0, 1, 1]), np.array([False, False, True])

    st = stochasticity(Exp, np.array([True, False]), 2)
    assert st == {
        "stochastic_pairs": 0.5,
        "stochastic_transitions": pytest.approx(2 / 3),
        "mixed_exit_pairs": 1.0,
    }
