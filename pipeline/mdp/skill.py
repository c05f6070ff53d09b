"""The skill MDP M' of Bendersky & Santos (2006) and greedy-policy agreement.

M' has the states ``S_skill + {tau}``: the skill states in their original order, then
``tau`` last (index ``n_skill``), absorbing and terminal. Transitions inside the skill are
copied from M; every transition to a state outside the skill goes to ``tau``. The reward
is 0 except on an exit transition ``(s, a) -> tau``, where it is set by an
:class:`~pipeline.mdp.rules.ExitRule`:

* :data:`~pipeline.mdp.rules.PAPER` (eq. 3): ``Q*_M(s, a)``. Exact when transitions are
  deterministic.
* :data:`~pipeline.mdp.rules.EXIT_VALUE`: the probability-weighted mean over the outside
  successors ``s'`` of ``R(s, a, s') + gamma * V*_M(s')`` (``V*`` = 0 at terminal states):
  the continuation value of the exit, exact for stochastic transitions too.
* :data:`~pipeline.mdp.rules.RETURN_TO_GO`: ``EXIT_VALUE``'s on the greedy pairs of ``q``
  (within ``TIE_TOL`` of the maximum), the lowest such value of any exiting pair elsewhere.
"""

import numpy as np

from pipeline.mdp._matrix import Matrix, block, column, multiply, row_sum, zeros
from pipeline.mdp.finite import FiniteMDP
from pipeline.mdp.rules import PAPER, ExitRule

#: Two actions tie as greedy when their Q-values are within this of the maximum.
TIE_TOL = 1e-9


def skill_mdp(
    mdp: FiniteMDP, skill: np.ndarray, q: np.ndarray, rule: ExitRule = PAPER
) -> FiniteMDP:
    """Build the skill MDP M' of ``mdp`` for the skill states ``skill``.

    The result has the form of ``mdp`` (dense in, dense out; sparse in, sparse out) and
    ``S' = n_skill + 1`` states, ``tau`` last. In dense form the exit reward of ``(s, a)``
    sits at ``R'[i, a, tau]`` (``i`` the index of ``s`` in M'); it is 0 where ``(s, a)``
    cannot leave the skill. A terminal state of M inside the skill stays terminal in M'.

    Args:
        mdp: The model M with the universal reward.
        skill: Bool array ``[S]`` marking ``S_skill`` (at least one state).
        q: Q-values ``[S, A]`` of ``mdp`` the exit reward is built from.
        rule: The exit rule (:data:`~pipeline.mdp.rules.PAPER`, eq. 3, or
            :data:`~pipeline.mdp.rules.EXIT_VALUE`).

    Returns:
        The skill MDP M'.

    Raises:
        ValueError: If an argument is malformed, or if the reward of M is non-zero on a
            possible transition ``s -> s'`` with both ends in the skill and ``s`` not
            terminal (the paper's precondition); the message names the first such
            ``(s, a, s')``.

    """
    n_states, n_actions = mdp.n_states, mdp.n_actions
    skill = _check_skill(skill, n_states)
    q = _check_q(q, n_states, n_actions)
    inside, outside = np.flatnonzero(skill), np.flatnonzero(~skill)
    rows = (inside[:, None] * n_actions + np.arange(n_actions)).ravel()
    p_rows, r_rows = mdp.p_rows[rows], mdp.r_rows[rows]
    p_in, p_out = p_rows[:, inside], p_rows[:, outside]
    live = ~np.repeat(mdp.terminal[inside], n_actions)
    _check_zero_reward_inside(p_in, r_rows[:, inside], live, inside, n_actions)

    exit_prob = row_sum(p_out)
    v = np.where(mdp.terminal, 0.0, q.max(axis=1))
    greedy = (q[inside] >= q[inside].max(axis=1, keepdims=True) - TIE_TOL).ravel()
    exit_reward = rule.expected(
        q[inside].ravel(), p_out, r_rows[:, outside], v[outside], mdp.gamma, exit_prob, greedy
    )
    exit_reward = np.where(exit_prob > 0, exit_reward, 0.0)
    return _assemble(mdp, p_in, exit_prob, exit_reward, mdp.terminal[inside])


def greedy_agrees(q_a: np.ndarray, q_b: np.ndarray, tie_tol: float = TIE_TOL) -> np.ndarray:
    """Per state, whether the greedy actions of ``q_a`` and ``q_b`` agree.

    A state agrees when the two sets of maximising actions intersect, an action being
    maximising when its Q-value is within ``tie_tol`` of the row's maximum.

    Args:
        q_a: Q-values ``[N, A]``.
        q_b: Q-values ``[N, A]`` of the same states.
        tie_tol: Absolute tolerance for ties.

    Returns:
        Bool array ``[N]``.

    """
    q_a, q_b = np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float)
    if q_a.ndim != 2 or q_a.shape != q_b.shape:
        raise ValueError(f"q_a and q_b must be 2-D of equal shape, got {q_a.shape}, {q_b.shape}")
    best_a = q_a >= q_a.max(axis=1, keepdims=True) - tie_tol
    best_b = q_b >= q_b.max(axis=1, keepdims=True) - tie_tol
    return np.any(best_a & best_b, axis=1)


def agreement(
    q_a: np.ndarray, q_b: np.ndarray, states: np.ndarray, tie_tol: float = TIE_TOL
) -> float:
    """The fraction of ``states`` where the greedy actions of ``q_a`` and ``q_b`` agree.

    See :func:`greedy_agrees` for the tie rule. Both Q arrays are indexed by the same state
    indices, so to compare M with M' pass ``q_M[skill]`` and ``q_M'[:-1]``.

    Args:
        q_a: Q-values ``[N, A]``.
        q_b: Q-values ``[N, A]``.
        states: Either a bool mask ``[N]`` or an integer array of row indices (used as
            given: a repeated index counts once per occurrence).
        tie_tol: Absolute tolerance for ties.

    Returns:
        A float in ``[0, 1]``.

    Raises:
        ValueError: If the shapes do not match or ``states`` selects no state.

    """
    agrees = greedy_agrees(q_a, q_b, tie_tol)
    states = np.asarray(states)
    if states.dtype == bool:
        if states.shape != agrees.shape:
            raise ValueError(f"bool states must have shape {agrees.shape}, got {states.shape}")
    elif not np.issubdtype(states.dtype, np.integer) or states.ndim != 1:
        raise ValueError("states must be a bool mask or a 1-D integer index array")
    elif states.size and not (states.min() >= 0 and states.max() < agrees.size):
        raise ValueError(f"state indices must lie in [0, {agrees.size})")
    selected = agrees[states]
    if selected.size == 0:
        raise ValueError("states selects no state")
    return float(selected.mean())


def _assemble(
    mdp: FiniteMDP,
    p_in: Matrix,
    exit_prob: np.ndarray,
    exit_reward: np.ndarray,
    skill_terminal: np.ndarray,
) -> FiniteMDP:
    n_skill, n_actions, sparse = len(skill_terminal), mdp.n_actions, mdp.is_sparse

    def with_tau(inside: Matrix, to_tau: np.ndarray, tau_to_tau: np.ndarray) -> Matrix:
        """Rows of the skill states, then of tau; columns of the skill states, then tau."""
        tau_row = [zeros((n_actions, n_skill), sparse), column(tau_to_tau, sparse)]
        return block([[inside, column(to_tau, sparse)], tau_row], sparse)

    P = with_tau(p_in, exit_prob, np.ones(n_actions))
    R = with_tau(zeros(p_in.shape, sparse), exit_reward, np.zeros(n_actions))
    if not sparse:
        P, R = (x.reshape(n_skill + 1, n_actions, n_skill + 1) for x in (P, R))
    return FiniteMDP(P=P, R=R, gamma=mdp.gamma, terminal=np.append(skill_terminal, True))


def _check_skill(skill: np.ndarray, n_states: int) -> np.ndarray:
    skill = np.asarray(skill)
    if skill.dtype != bool or skill.shape != (n_states,):
        raise ValueError(
            f"skill must be a bool array of shape ({n_states},), "
            f"got dtype {skill.dtype} shape {skill.shape}"
        )
    if not skill.any():
        raise ValueError("skill selects no state")
    return skill


def _check_q(q: np.ndarray, n_states: int, n_actions: int) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (n_states, n_actions) or not np.all(np.isfinite(q)):
        raise ValueError(f"q must be a finite array of shape ({n_states}, {n_actions})")
    return q


def _check_zero_reward_inside(
    p_in: Matrix, r_in: Matrix, live: np.ndarray, inside: np.ndarray, n_actions: int
) -> None:
    rows, cols = multiply(p_in > 0, r_in != 0).nonzero()
    keep = live[rows]
    if not keep.any():
        return
    rows, cols = rows[keep], cols[keep]
    first = int(np.argmin(rows.astype(np.int64) * len(inside) + cols))
    row, col = int(rows[first]), int(cols[first])
    s, a, s_next = int(inside[row // n_actions]), row % n_actions, int(inside[col])
    raise ValueError(
        "the universal reward must be 0 on transitions inside the skill (the paper's "
        f"precondition), but R[{s}, {a}, {s_next}] = {float(r_in[row, col])!r}"
    )
