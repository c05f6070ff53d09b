"""The simulator as oracle, and the statistics of the Hypothesis 2 verdict."""

import gymnasium as gym
import numpy as np
import pytest
import scipy.stats

from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.probe import FREE, discounted_rollouts, probe_rows
from pipeline.core.stats import (
    discordant,
    hierarchical_bootstrap,
    iqm,
    mcnemar_exact,
    shared_start_bootstrap,
    spearman_ci,
    stratified_bootstrap_iqm,
)
from pipeline.skills.h2.oracle import action_values

GAMMA = 0.98


def towards_light(obs):
    """A deterministic policy of observations: turn towards the light, else go straight."""
    bearing = np.asarray(obs)[:, 1]
    return np.where(bearing > 0.3, 1, np.where(bearing < -0.3, 2, 0))


def gym_return(env, pose, first, policy):
    """Discounted return of ``first`` at ``pose``, then ``policy``, stepped through Gymnasium."""
    obs, _ = env.reset(options={"pose": pose})
    action, total, k = first, 0.0, 0
    while True:
        obs, reward, terminated, truncated, _ = env.step(action)
        total += reward * GAMMA**k
        k += 1
        if terminated or truncated:
            return total
        action = int(policy(obs[None])[0])


def test_oracle_q_equals_a_step_by_step_gymnasium_rollout_exactly():
    batch = make_arena_batch("open", copies=4)  # no obstacle: every rollout ends at the light
    env = gym.make("urf/Open-v0").unwrapped
    poses = batch.sample_starts(np.random.default_rng(3), 5)
    try:
        q = action_values(batch, towards_light, poses, np.zeros(5), 3, GAMMA)
        want = [[gym_return(env, tuple(p), a, towards_light) for a in range(3)] for p in poses]
    finally:
        batch.close()
        env.close()
    assert q.shape == (5, 3)
    assert np.array_equal(q, np.array(want))
    assert np.all(q > 0)  # not a vacuous comparison: the returns differ from rollout to rollout


def test_the_time_limit_counts_from_the_recorded_tick():
    batch = make_arena_batch("open", copies=3)
    try:
        poses = batch.sample_starts(np.random.default_rng(0), 3)
        late = np.full(3, batch.rf.max_steps - 2)
        ev = discounted_rollouts(batch, towards_light, probe_rows(poses, late, [FREE] * 3), GAMMA)
    finally:
        batch.close()
    assert np.all(ev.steps <= 2)


def test_mcnemar_matches_scipys_exact_binomial_test():
    for b, c in [(9, 0), (3, 5), (0, 0), (12, 4), (1, 1), (40, 25)]:
        want = scipy.stats.binomtest(min(b, c), b + c, 0.5).pvalue if b + c else 1.0
        assert mcnemar_exact(b, c) == pytest.approx(want, rel=1e-12)
    assert discordant(np.array([1, 1, 0, 0], bool), np.array([1, 0, 1, 0], bool)) == (1, 1)


def test_iqm_is_scipys_trimmed_mean():
    x = np.random.default_rng(1).normal(size=12)
    assert iqm(x) == pytest.approx(scipy.stats.trim_mean(x, 0.25))


def test_hierarchical_bootstrap_of_constant_differences_is_that_constant():
    diffs = {"a": [np.full(50, 0.2), np.full(40, 0.2)], "b": [np.full(30, 0.2)]}
    mean, lo, hi = hierarchical_bootstrap(diffs, np.random.default_rng(0), 200, 0.9)
    assert (mean, lo, hi) == pytest.approx((0.2, 0.2, 0.2))


def test_hierarchical_bootstrap_matches_a_plain_loop_on_a_fixed_example():
    rng = np.random.default_rng(5)
    diffs = {a: [rng.normal(m, 1, 60) for _ in range(3)] for a, m in (("a", 0.0), ("b", 0.5))}
    mean, lo, hi = hierarchical_bootstrap(diffs, np.random.default_rng(7), 4000, 0.9)
    assert mean == pytest.approx(np.mean([np.mean([d.mean() for d in s]) for s in diffs.values()]))
    ref_rng, reps = np.random.default_rng(8), []
    for _ in range(4000):
        arena_means = []
        for seeds in diffs.values():
            chosen = [seeds[i] for i in ref_rng.integers(0, len(seeds), len(seeds))]
            arena_means.append(np.mean([ref_rng.choice(d, len(d)).mean() for d in chosen]))
        reps.append(np.mean(arena_means))
    ref_lo, ref_hi = np.quantile(reps, [0.05, 0.95])
    assert lo < mean < hi
    assert lo == pytest.approx(ref_lo, abs=0.03) and hi == pytest.approx(ref_hi, abs=0.03)


def test_stratified_bootstrap_iqm_brackets_the_iqm():
    values = {"a": np.array([0.0, 0.1, 0.2]), "b": np.array([0.3, 0.4, 0.5])}
    point, lo, hi = stratified_bootstrap_iqm(values, np.random.default_rng(0), 500, 0.95)
    assert point == pytest.approx(iqm(np.concatenate(list(values.values()))))
    assert lo <= point <= hi


def test_shared_start_bootstrap_of_constant_differences_is_that_constant():
    diffs = {"a": np.full((3, 50), 0.2), "b": np.full((2, 30), 0.2)}
    assert shared_start_bootstrap(diffs, np.random.default_rng(0), 200, 0.9) == pytest.approx(
        (0.2, 0.2, 0.2)
    )


def test_shared_start_bootstrap_matches_a_plain_loop_on_a_fixed_example():
    rng = np.random.default_rng(5)
    diffs = {a: rng.normal(m, 1, (3, 60)) for a, m in (("a", 0.0), ("b", 0.5))}
    mean, lo, hi = shared_start_bootstrap(diffs, np.random.default_rng(7), 4000, 0.9)
    assert mean == pytest.approx(np.mean([d.mean() for d in diffs.values()]))
    ref_rng, reps = np.random.default_rng(8), []
    for _ in range(4000):
        arena_means = []
        for d in diffs.values():
            starts = ref_rng.integers(0, d.shape[1], d.shape[1])  # once, for every seed
            seeds = ref_rng.integers(0, d.shape[0], d.shape[0])
            arena_means.append(d[seeds][:, starts].mean())
        reps.append(np.mean(arena_means))
    ref_lo, ref_hi = np.quantile(reps, [0.05, 0.95])
    assert lo < mean < hi
    assert lo == pytest.approx(ref_lo, abs=0.03) and hi == pytest.approx(ref_hi, abs=0.03)


def test_a_start_shared_by_every_seed_widens_the_interval_over_independent_draws():
    """Seeds that fail on the same hard starts: independent resampling is overconfident."""
    hard = np.zeros(200)
    hard[:20] = -1.0  # every seed loses the same 10 % of the starts
    same = np.tile(hard, (5, 1))
    _, lo_shared, hi_shared = shared_start_bootstrap(
        {"a": same}, np.random.default_rng(0), 2000, 0.9
    )
    _, lo_indep, hi_indep = hierarchical_bootstrap(
        {"a": list(same)}, np.random.default_rng(0), 2000, 0.9
    )
    assert hi_shared - lo_shared > 1.8 * (hi_indep - lo_indep)


def test_shared_start_bootstrap_refuses_ragged_or_empty_arrays():
    with pytest.raises(ValueError, match="seeds, shared starts"):
        shared_start_bootstrap({"a": np.zeros(10)}, np.random.default_rng(0), 10, 0.9)
    with pytest.raises(ValueError, match="seeds, shared starts"):
        shared_start_bootstrap({"a": np.zeros((0, 10))}, np.random.default_rng(0), 10, 0.9)


def test_spearman_ci_is_scipys_rho_with_an_interval_around_it():
    rng = np.random.default_rng(2)
    x = rng.normal(size=40)
    y = x + rng.normal(0, 0.5, 40)
    rho, lo, hi = spearman_ci(x, y, np.random.default_rng(0), 500, 0.95)
    assert rho == pytest.approx(scipy.stats.spearmanr(x, y).statistic)
    assert 0 < lo < rho < hi <= 1
    with pytest.raises(ValueError, match=">= 3 pairs"):
        spearman_ci(x[:2], y[:2], np.random.default_rng(0), 10, 0.9)
