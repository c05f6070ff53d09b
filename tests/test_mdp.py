"""Unit specification of ``pipeline.mdp``: validation, tau's indexing, estimation, ties, CLI."""

import numpy as np
import pytest
import scipy.sparse as sp

from pipeline.mdp import (
    EXIT_VALUE,
    PAPER,
    RULES,
    FiniteMDP,
    agreement,
    disjoint_union,
    estimate_mdp,
    exit_rule,
    expected_reward,
    q_values,
    skill_mdp,
    to_dense,
    to_sparse,
)
from pipeline.mdp.__main__ import main
from pipeline.mdp.check import run_check
from pipeline.mdp.random_mdps import random_skill_problem

TOL = 1e-12


def dense_mdp(
    successor: dict,
    reward: dict,
    n_states: int,
    n_actions: int,
    gamma: float = 0.9,
    terminal: tuple[int, ...] = (),
) -> FiniteMDP:
    """A dense MDP from ``{(s, a): {s': prob}}`` and ``{(s, a, s'): reward}``.

    Pairs missing from ``successor`` stay in place.
    """
    P = np.zeros((n_states, n_actions, n_states))
    R = np.zeros_like(P)
    for s in range(n_states):
        for a in range(n_actions):
            for s_next, prob in successor.get((s, a), {s: 1.0}).items():
                P[s, a, s_next] = prob
    for (s, a, s_next), value in reward.items():
        R[s, a, s_next] = value
    is_terminal = np.zeros(n_states, dtype=bool)
    is_terminal[list(terminal)] = True
    return FiniteMDP(P=P, R=R, gamma=gamma, terminal=is_terminal)


def five_state_mdp() -> FiniteMDP:
    """Skill {1, 3, 4}; state 2 is a +10 terminal, state 4 a neutral terminal.

    From 1: a0 -> 3; a1 -> 0 (p 0.25) or 2 (p 0.75, reward 10). From 3: a0 -> 1 (p 0.5)
    or 4 (p 0.5); a1 -> 0 (reward -1). From 0: a0 -> 1, a1 -> 2 (reward 10).
    """
    return dense_mdp(
        successor={
            (0, 0): {1: 1.0}, (0, 1): {2: 1.0},
            (1, 0): {3: 1.0}, (1, 1): {0: 0.25, 2: 0.75},
            (3, 0): {1: 0.5, 4: 0.5}, (3, 1): {0: 1.0},
        },
        reward={(0, 1, 2): 10.0, (1, 1, 2): 10.0, (3, 1, 0): -1.0},
        n_states=5, n_actions=2, terminal=(2, 4),
    )  # fmt: skip


SKILL = np.array([False, True, False, True, True])


# --- FiniteMDP validation -------------------------------------------------------------


def test_finite_mdp_reports_its_sizes_in_both_forms():
    mdp = five_state_mdp()
    for form in (mdp, to_sparse(mdp)):
        assert (form.n_states, form.n_actions) == (5, 2)
    assert not mdp.is_sparse and to_sparse(mdp).is_sparse
    assert isinstance(to_sparse(mdp).P, sp.csr_array)


def test_finite_mdp_accepts_scipy_sparse_matrices_of_shape_sa_by_s():
    mdp = FiniteMDP(P=sp.csr_matrix(np.eye(2)[[0, 0, 1, 1]]), R=sp.csr_matrix((4, 2)),
                    gamma=0.5, terminal=np.array([False, True]))  # fmt: skip
    assert (mdp.n_states, mdp.n_actions) == (2, 2)


def test_finite_mdp_accepts_row_sums_within_1e_9():
    P = np.array([[[1.0 + 5e-10]]])
    FiniteMDP(P=P, R=np.zeros_like(P), gamma=0.5, terminal=np.array([False]))


def good_arguments() -> dict:
    mdp = five_state_mdp()
    return {"P": mdp.P, "R": mdp.R, "gamma": mdp.gamma, "terminal": mdp.terminal}


def with_row(s: int, a: int, row: list[float]) -> np.ndarray:
    """``P`` of the five-state MDP with the row of ``(s, a)`` replaced."""
    P = five_state_mdp().P.copy()
    P[s, a] = row
    return P


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"P": np.ones((5, 2))}, r"P must be a non-empty array of shape \[S, A, S\]"),
        ({"P": np.full((5, 2, 4), 0.25)}, r"R has shape .* P has shape"),
        ({"P": np.full((5, 2, 4), 0.25), "R": np.zeros((5, 2, 4))}, r"shape \[S, A, S\]"),
        ({"R": np.zeros((5, 2, 4))}, "R has shape"),
        ({"P": np.full((5, 2, 5), 0.3)}, r"rows of P must sum to 1 .* P\[0, 0, :\] sums to"),
        ({"P": with_row(0, 0, [-1.0, 2.0, 0.0, 0.0, 0.0])}, "negative probabilities"),
        ({"R": np.full((5, 2, 5), np.nan)}, "R contains non-finite"),
        ({"gamma": 1.0}, r"gamma must be in \[0, 1\), got 1.0"),
        ({"gamma": -0.1}, "gamma must be in"),
        ({"terminal": np.zeros(5, dtype=int)}, "terminal must be a bool array"),
        ({"terminal": np.zeros(4, dtype=bool)}, r"terminal must be a bool array of shape \(5,\)"),
        ({"P": sp.csr_array(np.eye(5))}, "must both be dense arrays or both scipy.sparse"),
    ],
)
def test_finite_mdp_rejects_bad_input_naming_what_is_wrong(change, message):
    with pytest.raises(ValueError, match=message):
        FiniteMDP(**(good_arguments() | change))


def test_finite_mdp_rejects_a_sparse_shape_that_is_not_s_times_a_by_s():
    with pytest.raises(ValueError, match=r"shape \(S\*A, S\)"):
        FiniteMDP(P=sp.csr_array(np.ones((3, 2)) / 2), R=sp.csr_array((3, 2)), gamma=0.5,
                  terminal=np.zeros(2, dtype=bool))  # fmt: skip


def test_finite_mdp_names_the_bad_row_of_a_sparse_model():
    P = sp.csr_array(np.array([[1.0, 0.0], [1.0, 0.0], [0.5, 0.0], [0.0, 1.0]]))
    with pytest.raises(ValueError, match=r"P\[1, 0, :\] sums to 0.5"):
        FiniteMDP(P=P, R=sp.csr_array((4, 2)), gamma=0.5, terminal=np.zeros(2, dtype=bool))


# --- q_values -------------------------------------------------------------------------


def test_q_values_of_a_hand_solved_mdp():
    # Q(1, a0) = 0.9 V(3); Q(1, a1) = 0.75 * 10 + 0.25 * 0.9 V(0); Q(0, a1) = 10.
    # Q(3, a0) = 0.5 * 0.9 V(1); Q(3, a1) = -1 + 0.9 V(0).
    # V(0) = 10, V(1) = 7.5 + 2.25 = 9.75, V(3) = max(4.3875, 8) = 8, Q(0, a0) = 8.775.
    q = q_values(five_state_mdp(), tol=TOL)
    expected = [[8.775, 10.0], [7.2, 9.75], [0.0, 0.0], [4.3875, 8.0], [0.0, 0.0]]
    np.testing.assert_allclose(q, expected, atol=1e-10)


def test_q_values_with_gamma_0_is_the_expected_reward():
    mdp = five_state_mdp()
    mdp0 = FiniteMDP(P=mdp.P, R=mdp.R, gamma=0.0, terminal=np.zeros(5, dtype=bool))
    np.testing.assert_array_equal(q_values(mdp0), expected_reward(mdp0))


def test_q_values_of_a_terminal_state_are_0_whatever_its_rows_say():
    mdp = dense_mdp({(0, 0): {1: 1.0}, (1, 0): {0: 1.0}}, {(1, 0, 0): 5.0, (0, 0, 1): 1.0}, 2, 1,
                    terminal=(1,))  # fmt: skip
    np.testing.assert_allclose(q_values(mdp, tol=TOL), [[1.0], [0.0]])


def test_q_values_error_is_below_tol():
    mdp, _ = random_skill_problem(np.random.default_rng(3), 12, 3, "stochastic", gamma=0.95)
    exact = q_values(mdp, tol=1e-13)
    for tol in (1e-1, 1e-3, 1e-6):
        assert np.max(np.abs(q_values(mdp, tol=tol) - exact)) < tol


def test_q_values_rejects_a_non_positive_tol():
    with pytest.raises(ValueError, match="tol must be positive"):
        q_values(five_state_mdp(), tol=0.0)


def test_dense_and_sparse_forms_give_the_same_q_values():
    mdp = five_state_mdp()
    np.testing.assert_allclose(q_values(to_sparse(mdp), tol=TOL), q_values(mdp, tol=TOL),
                               atol=1e-11)  # fmt: skip
    np.testing.assert_array_equal(to_dense(to_sparse(mdp)).P, mdp.P)


def test_disjoint_union_keeps_the_q_values_of_each_part():
    parts = [five_state_mdp(), dense_mdp({(0, 0): {1: 1.0}}, {(0, 0, 1): 3.0}, 2, 2, terminal=(1,))]
    union = disjoint_union(parts)
    expected = np.vstack([q_values(m, tol=TOL) for m in parts])
    np.testing.assert_allclose(q_values(union, tol=TOL), expected, atol=1e-11)


# --- skill_mdp: tau's indexing and the two rules ----------------------------------------


def test_skill_mdp_keeps_skill_states_in_order_and_puts_tau_last():
    mdp = five_state_mdp()
    m_skill = skill_mdp(mdp, SKILL, q_values(mdp, tol=TOL), PAPER)
    # M' states: 0 <- 1, 1 <- 3, 2 <- 4 (neutral terminal), 3 = tau.
    assert m_skill.n_states == 4 and m_skill.n_actions == 2
    np.testing.assert_array_equal(m_skill.terminal, [False, False, True, True])
    np.testing.assert_array_equal(m_skill.P[3], [[0, 0, 0, 1], [0, 0, 0, 1]])  # tau absorbs
    np.testing.assert_array_equal(m_skill.P[0], [[0, 1, 0, 0], [0, 0, 0, 1]])  # 1 -> 3 | out
    np.testing.assert_array_equal(m_skill.P[1], [[0.5, 0, 0.5, 0], [0, 0, 0, 1]])  # 3 -> 1, 4
    np.testing.assert_array_equal(m_skill.P[2], [[0, 0, 1, 0], [0, 0, 1, 0]])  # 4 absorbs


def test_skill_mdp_sums_the_probabilities_of_all_outside_successors_into_tau():
    mdp = dense_mdp({(0, 0): {0: 0.2, 1: 0.3, 2: 0.5}}, {}, 3, 1)
    m_skill = skill_mdp(mdp, np.array([True, False, False]), np.zeros((3, 1)), PAPER)
    np.testing.assert_allclose(m_skill.P[0, 0], [0.2, 0.8])


def test_paper_rule_pays_q_on_the_exit_transition_and_0_elsewhere():
    mdp = five_state_mdp()
    q = q_values(mdp, tol=TOL)
    m_skill = skill_mdp(mdp, SKILL, q, PAPER)
    expected_exit = [[0.0, q[1, 1]], [0.0, q[3, 1]], [0.0, 0.0]]  # (1, a0), (3, a0) stay in
    np.testing.assert_allclose(m_skill.R[:3, :, 3], expected_exit)
    assert np.all(m_skill.R[:, :, :3] == 0) and np.all(m_skill.R[3] == 0)


def test_exit_value_rule_pays_the_mean_continuation_value_of_the_outside_successors():
    mdp = five_state_mdp()
    m_skill = skill_mdp(mdp, SKILL, q_values(mdp, tol=TOL), EXIT_VALUE)
    # (1, a1): 0.25 -> 0 (r 0, V 10), 0.75 -> terminal 2 (r 10, V 0): (0.25*9 + 0.75*10) / 1.
    # (3, a1): -> 0 with r -1: -1 + 0.9 * 10 = 8.
    np.testing.assert_allclose(m_skill.R[:2, 1, 3], [0.25 * 9.0 + 0.75 * 10.0, 8.0])


def test_skill_mdp_keeps_the_form_of_its_input():
    mdp = five_state_mdp()
    q = q_values(mdp, tol=TOL)
    for rule in RULES:
        dense, sparse = skill_mdp(mdp, SKILL, q, rule), skill_mdp(to_sparse(mdp), SKILL, q, rule)
        assert not dense.is_sparse and sparse.is_sparse
        np.testing.assert_allclose(to_dense(sparse).P, dense.P)
        np.testing.assert_allclose(to_dense(sparse).R, dense.R)
        np.testing.assert_array_equal(sparse.terminal, dense.terminal)


def test_skill_mdp_rejects_reward_inside_the_skill_naming_the_transition():
    mdp = dense_mdp({(3, 1): {1: 0.5, 4: 0.5}}, {(3, 1, 4): 2.0, (3, 1, 1): 0.0}, 5, 2)
    with pytest.raises(ValueError, match=r"precondition.*R\[3, 1, 4\] = 2.0"):
        skill_mdp(mdp, SKILL, np.zeros((5, 2)), PAPER)


def test_skill_mdp_ignores_rewards_of_impossible_or_terminal_transitions():
    mdp = dense_mdp({(1, 0): {3: 1.0}, (4, 0): {3: 1.0}}, {(1, 0, 4): 5.0, (4, 0, 3): 5.0}, 5, 1,
                    terminal=(4,))  # fmt: skip
    skill_mdp(mdp, SKILL, np.zeros((5, 1)), PAPER)  # P(1,0,4) = 0 and 4 is terminal


def test_an_unknown_rule_name_is_refused_where_it_enters():
    with pytest.raises(ValueError, match="rule must be one of paper, exit_value, got 'eq3'"):
        exit_rule("eq3")
    assert exit_rule("paper") is PAPER and exit_rule(EXIT_VALUE) is EXIT_VALUE


@pytest.mark.parametrize(
    ("skill", "q", "rule", "message"),
    [
        (SKILL.astype(int), np.zeros((5, 2)), PAPER, "skill must be a bool array"),
        (SKILL[:4], np.zeros((5, 2)), PAPER, r"shape \(5,\)"),
        (np.zeros(5, dtype=bool), np.zeros((5, 2)), PAPER, "skill selects no state"),
        (SKILL, np.zeros((5, 3)), PAPER, r"q must be a finite array of shape \(5, 2\)"),
    ],
)
def test_skill_mdp_rejects_bad_arguments(skill, q, rule, message):
    with pytest.raises(ValueError, match=message):
        skill_mdp(five_state_mdp(), skill, q, rule)


# --- agreement --------------------------------------------------------------------------


def test_agreement_counts_a_state_when_the_sets_of_maximising_actions_intersect():
    q_a = np.array([[1.0, 1.0, 0.0], [1.0, 1.0 - 1e-10, 0.0], [1.0, 1.0 - 1e-8, 0.0]])
    q_b = np.array([[0.0, 1.0, 0.5], [0.0, 1.0, 0.5], [0.0, 1.0, 0.5]])
    # row 0: {0, 1} & {1}; row 1: tie within 1e-9, so {0, 1} & {1}; row 2: {0} & {1}.
    assert agreement(q_a, q_b, np.array([0, 1])) == 1.0
    assert agreement(q_a, q_b, np.array([2])) == 0.0
    assert agreement(q_a, q_b, np.array([True, True, True])) == pytest.approx(2 / 3)


def test_agreement_takes_an_index_array_as_given():
    q_a, q_b = np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([[1.0, 0.0], [1.0, 0.0]])
    assert agreement(q_a, q_b, np.array([0, 0, 0, 1])) == 0.75
    assert agreement(q_a, q_b, np.array([False, True])) == 0.0


@pytest.mark.parametrize(
    ("states", "message"),
    [
        (np.array([], dtype=int), "selects no state"),
        (np.array([False, False]), "selects no state"),
        (np.array([True]), r"bool states must have shape \(2,\)"),
        (np.array([0, 2]), r"indices must lie in \[0, 2\)"),
        (np.array([0.0]), "bool mask or a 1-D integer index array"),
    ],
)
def test_agreement_rejects_bad_states(states, message):
    with pytest.raises(ValueError, match=message):
        agreement(np.zeros((2, 2)), np.zeros((2, 2)), states)


def test_agreement_rejects_q_arrays_of_different_shapes():
    with pytest.raises(ValueError, match="equal shape"):
        agreement(np.zeros((2, 2)), np.zeros((2, 3)), np.array([0]))


# --- estimate_mdp -----------------------------------------------------------------------


def test_estimate_mdp_of_a_hand_counted_example():
    # (0, a0): twice to 1, once to 2.    (0, a1): to 0 with rewards 2 and 4.
    # (1, a1): done with +100 and -1 (s_next ignored), once to 2 with 0.  Others unseen.
    s = np.array([0, 0, 0, 0, 0, 1, 1, 1])
    a = np.array([0, 0, 0, 1, 1, 1, 1, 1])
    r = np.array([0.0, 0.0, 0.0, 2.0, 4.0, 100.0, -1.0, 0.0])
    s_next = np.array([1, 1, 2, 0, 0, 2, 0, 2])
    done = np.array([False] * 5 + [True, True, False])
    mdp = estimate_mdp(s, a, r, s_next, done, n_states=3, n_actions=2, gamma=0.9)

    assert mdp.is_sparse and (mdp.n_states, mdp.n_actions) == (4, 2)
    np.testing.assert_array_equal(mdp.terminal, [False, False, False, True])
    P, R = to_dense(mdp).P, to_dense(mdp).R
    expected_P = np.zeros((4, 2, 4))
    expected_P[0, 0, [1, 2]] = [2 / 3, 1 / 3]
    expected_P[0, 1, 0] = 1.0
    expected_P[1, 1, [2, 3]] = [1 / 3, 2 / 3]
    expected_P[1, 0, 1] = expected_P[2, :, 2] = expected_P[3, :, 3] = 1.0  # unseen: absorbing
    np.testing.assert_allclose(P, expected_P)
    expected_R = np.zeros((4, 2, 4))
    expected_R[0, 1, 0] = 3.0
    expected_R[1, 1, 3] = 49.5
    np.testing.assert_allclose(R, expected_R)


def test_estimate_mdp_of_no_experience_is_all_self_absorbing():
    empty = np.array([], dtype=int)
    mdp = estimate_mdp(empty, empty, empty.astype(float), empty, empty.astype(bool), 2, 2, 0.9)
    np.testing.assert_array_equal(to_dense(mdp).P, np.repeat(np.eye(3)[:, None, :], 2, axis=1))
    np.testing.assert_array_equal(q_values(mdp), np.zeros((3, 2)))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"s": np.array([0, 3])}, r"s must lie in \[0, 3\)"),
        ({"a": np.array([0, -1])}, r"a must lie in \[0, 2\)"),
        ({"s_next": np.array([0, 5])}, r"s_next must lie in \[0, 3\)"),
        ({"s": np.array([0.0, 1.0])}, "s must be a 1-D integer array"),
        ({"r": np.array([0.0])}, "equal length"),
        ({"r": np.array([0.0, np.inf])}, "r must be finite"),
        ({"done": np.array([0, 1])}, "done must be a bool array"),
        ({"n_actions": 0}, "at least 1"),
    ],
)
def test_estimate_mdp_rejects_bad_experience(change, message):
    experience = {"s": np.array([0, 1]), "a": np.array([0, 1]), "r": np.array([0.0, 1.0]),
                  "s_next": np.array([1, 2]), "done": np.array([False, True]),
                  "n_states": 3, "n_actions": 2, "gamma": 0.9}  # fmt: skip
    with pytest.raises(ValueError, match=message):
        estimate_mdp(**(experience | change))


# --- the command line -------------------------------------------------------------------


def test_check_rows_on_a_small_run():
    rows = {(r.family, r.rule): r for r in run_check(12, 3, trials=40, seed=0)}
    for key in [("deterministic", "paper"), ("deterministic", "exit_value"),
                ("stochastic", "exit_value")]:  # fmt: skip
        assert rows[key].all_agree == 1.0 and rows[key].max_q_error < 1e-8
    assert rows["stochastic", "paper"].all_agree < 1.0


def test_return_to_go_keeps_the_optimal_policy_on_every_skill_state_of_both_families():
    """Greedy pairs paid their worth, every other pair the lowest worth: exact, also stochastic."""
    rows = {(r.family, r.rule): r for r in run_check(12, 3, trials=40, seed=0)}
    for family in ("deterministic", "stochastic"):
        assert rows[family, "return_to_go"].all_agree == 1.0
        assert rows[family, "return_to_go"].max_q_error > 0  # the others are paid less


def test_check_command_prints_one_table_row_per_family_and_rule(capsys):
    assert main(["check", "--states", "8", "--actions", "2", "--trials", "5", "--seed", "1"]) == 0
    table = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ")]
    assert len(table) == 7  # header + deterministic/stochastic x paper/exit_value/return_to_go


def test_bench_command_prints_its_timings(capsys):
    assert main(["bench", "--states", "300", "--transitions", "1000"]) == 0
    out = capsys.readouterr().out
    assert "q_values(M)" in out and "skill_mdp" in out and "estimate_mdp" in out


@pytest.mark.parametrize(
    "argv",
    [["check", "--states", "2"], ["check", "--trials", "x"], ["check", "--gamma", "1"], ["chek"]],
)
def test_a_bad_argument_gives_a_one_line_error(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error:" in err


@pytest.mark.parametrize("command", ["check", "bench"])
def test_each_command_describes_its_options_and_their_defaults(command, capsys):
    with pytest.raises(SystemExit) as ended:
        main([command, "--help"])
    text = capsys.readouterr().out
    assert ended.value.code == 0
    assert "--states STATES" in text and "(default: " in text and "discount, in [0, 1)" in text
