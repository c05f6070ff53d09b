"""Laws of ``pipeline.mdp`` that hold for every generated MDP (Hypothesis).

The central ones: with deterministic transitions both rules give M' the greedy policy of
M on the skill (and Q_M' = Q_M there); with stochastic transitions ``exit_value`` still
does, while ``paper`` (eq. 3) can change the greedy action — shown by an explicit example.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.mdp import (
    EXIT_VALUE,
    PAPER,
    RULES,
    ExitRule,
    FiniteMDP,
    agreement,
    disjoint_union,
    estimate_mdp,
    expected_reward,
    q_values,
    skill_mdp,
    to_dense,
    to_sparse,
)
from pipeline.mdp.random_mdps import SkillProblem, random_skill_problem

TOL = 1e-12  # value-iteration error bound, far below the 1e-9 tie and 1e-8 Q tolerances
EXAMPLES = settings(max_examples=150, deadline=None)


@st.composite
def skill_problems(draw: st.DrawFn, family: str) -> SkillProblem:
    """Random MDPs of ``family`` with a skill subset, in dense or sparse form."""
    return random_skill_problem(
        np.random.default_rng(draw(st.integers(0, 2**32 - 1))),
        n_states=draw(st.integers(4, 14)),
        n_actions=draw(st.integers(1, 4)),
        family=family,
        n_successors=draw(st.integers(2, 4)),
        gamma=draw(st.floats(0.0, 0.95)),
        sparse=draw(st.booleans()),
    )


def solve_on_skill(problem: SkillProblem, rule: ExitRule) -> tuple[np.ndarray, np.ndarray]:
    """``(Q_M, Q_M')`` on the skill states, rows aligned."""
    q = q_values(problem.mdp, tol=TOL)
    q_skill = q_values(skill_mdp(problem.mdp, problem.skill, q, rule), tol=TOL)
    return q[problem.skill], q_skill[:-1]


def agrees_everywhere(q_m: np.ndarray, q_skill: np.ndarray) -> bool:
    return agreement(q_m, q_skill, np.arange(len(q_m))) == 1.0


# --- eq. 3 and the exit_value rule ------------------------------------------------------


@EXAMPLES
@given(skill_problems("deterministic"), st.sampled_from(RULES))
def test_deterministic_mdps_keep_the_greedy_policy_and_q_on_the_skill_under_both_rules(
    problem, rule
):
    q_m, q_skill = solve_on_skill(problem, rule)
    assert agrees_everywhere(q_m, q_skill)
    np.testing.assert_allclose(q_skill, q_m, rtol=0, atol=1e-8)


@EXAMPLES
@given(skill_problems("stochastic"))
def test_stochastic_mdps_keep_the_greedy_policy_and_q_on_the_skill_under_exit_value(problem):
    q_m, q_skill = solve_on_skill(problem, EXIT_VALUE)
    assert agrees_everywhere(q_m, q_skill)
    np.testing.assert_allclose(q_skill, q_m, rtol=0, atol=1e-8)


def test_paper_rule_changes_the_greedy_action_in_a_stochastic_example():
    # State 0 is the skill; 1 is a terminal paying +100 on entry, 2 one paying +40.
    # a0 from 0: stay with p 0.9, reach 1 with p 0.1.  a1 from 0: reach 2.  gamma 0.9.
    # M:   Q(0, a0) = 0.1 * 100 + 0.9 * 0.9 * Q(0, a0) = 10 / 0.19 = 52.63 > Q(0, a1) = 40.
    # M' (paper): the exit of a0 pays Q(0, a0) = 52.63 but is reached with p 0.1 only:
    #      Q'(0, a0) = 0.1 * 52.63 + 0.81 * V'(0) = 5.263 + 0.81 * 40 = 37.66 < Q'(0, a1) = 40.
    # M' (exit_value): the exit of a0 pays 100 + 0.9 * V(1) = 100, so Q'(0, a0) = 52.63.
    P = np.zeros((3, 2, 3))
    P[0, 0] = [0.9, 0.1, 0.0]
    P[0, 1] = [0.0, 0.0, 1.0]
    P[1, :, 1] = P[2, :, 2] = 1.0
    R = np.zeros_like(P)
    R[0, 0, 1], R[0, 1, 2] = 100.0, 40.0
    mdp = FiniteMDP(P=P, R=R, gamma=0.9, terminal=np.array([False, True, True]))
    skill = np.array([True, False, False])

    q_m, q_paper = solve_on_skill(SkillProblem(mdp, skill), PAPER)
    np.testing.assert_allclose(q_m, [[10 / 0.19, 40.0]])
    np.testing.assert_allclose(q_paper, [[0.1 * 10 / 0.19 + 0.81 * 40.0, 40.0]])
    assert np.argmax(q_m[0]) == 0 and np.argmax(q_paper[0]) == 1
    assert agreement(q_m, q_paper, np.array([0])) == 0.0

    _, q_exit = solve_on_skill(SkillProblem(mdp, skill), EXIT_VALUE)
    np.testing.assert_allclose(q_exit, q_m)


# --- the solver and the two forms --------------------------------------------------------


@EXAMPLES
@given(skill_problems("stochastic"))
def test_q_values_satisfy_the_bellman_optimality_equation(problem):
    mdp = problem.mdp
    q = q_values(mdp, tol=TOL)
    v = np.where(mdp.terminal, 0.0, q.max(axis=1))
    backup = expected_reward(mdp) + mdp.gamma * (mdp.p_rows @ v).reshape(q.shape)
    backup[mdp.terminal] = 0.0
    np.testing.assert_allclose(q, backup, rtol=0, atol=1e-10)


@EXAMPLES
@given(skill_problems("stochastic"), st.sampled_from(RULES))
def test_dense_and_sparse_forms_give_the_same_results(problem, rule):
    dense, sparse = to_dense(problem.mdp), to_sparse(problem.mdp)
    q_dense, q_sparse = q_values(dense, tol=TOL), q_values(sparse, tol=TOL)
    np.testing.assert_allclose(q_sparse, q_dense, rtol=0, atol=1e-10)
    skill_dense = skill_mdp(dense, problem.skill, q_dense, rule)
    skill_sparse = to_dense(skill_mdp(sparse, problem.skill, q_dense, rule))
    np.testing.assert_allclose(skill_sparse.P, skill_dense.P, rtol=0, atol=1e-15)
    np.testing.assert_allclose(skill_sparse.R, skill_dense.R, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(skill_sparse.terminal, skill_dense.terminal)


@settings(max_examples=20, deadline=None)
@given(st.lists(skill_problems("stochastic"), min_size=1, max_size=4).filter(
    lambda ps: len({(p.mdp.n_actions, p.mdp.gamma) for p in ps}) == 1
))  # fmt: skip
def test_a_disjoint_union_keeps_the_q_values_of_its_parts(problems):
    union = disjoint_union([p.mdp for p in problems])
    expected = np.vstack([q_values(p.mdp, tol=TOL) for p in problems])
    np.testing.assert_allclose(q_values(union, tol=TOL), expected, rtol=0, atol=1e-10)


# --- the random families ------------------------------------------------------------------


@EXAMPLES
@given(skill_problems("stochastic"))
def test_stochastic_skill_actions_can_both_stay_in_and_leave_the_skill(problem):
    mdp, skill = to_dense(problem.mdp), problem.skill
    live_skill = skill & ~mdp.terminal
    assert np.all(mdp.P[live_skill][:, :, skill].sum(axis=2) > 0)
    assert np.all(mdp.P[live_skill][:, :, ~skill].sum(axis=2) > 0)


@EXAMPLES
@given(skill_problems("deterministic"))
def test_deterministic_family_has_one_successor_terminals_and_no_reward_inside_the_skill(problem):
    mdp, skill = to_dense(problem.mdp), problem.skill
    assert np.all(np.isin(mdp.P, [0.0, 1.0]))
    assert np.all(mdp.R[skill][:, :, skill] == 0)
    assert mdp.terminal.sum() >= 3


# --- estimate_mdp ------------------------------------------------------------------------


@EXAMPLES
@given(skill_problems("deterministic"))
def test_estimate_mdp_of_one_transition_per_pair_recovers_a_deterministic_mdp(problem):
    # One observed transition per (s, a) of every non-terminal state; entering a terminal
    # state ends the episode. Terminal states of M are never left, so they stay unseen.
    mdp = to_dense(problem.mdp)
    s, a = np.nonzero(~mdp.terminal[:, None] & np.ones(mdp.n_actions, dtype=bool))
    s_next = mdp.P[s, a].argmax(axis=1)
    estimated = estimate_mdp(
        s, a, mdp.R[s, a, s_next], s_next, mdp.terminal[s_next],
        mdp.n_states, mdp.n_actions, mdp.gamma,
    )  # fmt: skip
    q = q_values(mdp, tol=TOL)
    np.testing.assert_allclose(q_values(estimated, tol=TOL)[:-1], q, rtol=0, atol=1e-9)
