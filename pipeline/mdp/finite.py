"""Finite MDPs and their optimal Q-values by value iteration.

A :class:`FiniteMDP` comes in one of two forms, and every function of
:mod:`pipeline.mdp` accepts both:

* **dense** — ``P`` and ``R`` are float ndarrays of shape ``[S, A, S]``;
* **sparse** — ``P`` and ``R`` are ``scipy.sparse`` matrices of shape ``(S*A, S)`` whose
  row ``s*A + a`` belongs to ``(s, a)`` (stored as ``csr_array``). Used for arena-scale
  models with tens of thousands of states.

``R[s, a, s']`` is the reward of the transition ``s, a -> s'``. A terminal state is
absorbing with value 0: its Q-values are 0 whatever its rows of ``P`` and ``R`` say, and
a transition *into* it is still paid its reward.
"""

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from pipeline.mdp._matrix import Matrix, is_sparse, multiply, row_sum

#: Largest allowed deviation of a row of ``P`` from summing to 1.
ROW_SUM_TOL = 1e-9
#: Value iteration also stops once a sweep changes V by no more than this many ulps of
#: max|V|: below that the change is float64 rounding, not convergence.
_ROUNDING_ULPS = 16


@dataclass(frozen=True, eq=False, repr=False)
class FiniteMDP:
    """A finite discounted MDP ``<S, A, P, R>`` with absorbing terminal states.

    Attributes:
        P: Transition probabilities, ``[S, A, S]`` ndarray or sparse ``(S*A, S)``.
        R: Transition rewards in the same form and shape as ``P``.
        gamma: Discount factor in ``[0, 1)``.
        terminal: Bool array ``[S]``; terminal states are absorbing with value 0.

    Raises:
        ValueError: If a shape, a row sum of ``P`` (within 1e-9), a probability, a reward
            or ``gamma`` is invalid; the message names what is wrong.
    """

    P: np.ndarray | sp.csr_array
    R: np.ndarray | sp.csr_array
    gamma: float
    terminal: np.ndarray

    def __post_init__(self) -> None:
        sparse = is_sparse(self.P)
        if is_sparse(self.R) != sparse:
            raise ValueError("P and R must both be dense arrays or both scipy.sparse")
        if sparse:
            P, R = _as_csr(self.P), _as_csr(self.R)
        else:
            P, R = _as_dense(self.P, "P"), _as_dense(self.R, "R")
        if R.shape != P.shape:
            raise ValueError(f"R has shape {R.shape}, P has shape {P.shape}; they must match")
        n_states = P.shape[1] if sparse else P.shape[0]
        if not sparse and P.shape[2] != n_states:
            raise ValueError(f"P must have shape [S, A, S], got {P.shape}")
        if sparse and (n_states == 0 or P.shape[0] % n_states or P.shape[0] == 0):
            raise ValueError(f"sparse P must have shape (S*A, S) with A >= 1, got {P.shape}")
        terminal = np.asarray(self.terminal)
        if terminal.dtype != bool or terminal.shape != (n_states,):
            raise ValueError(
                f"terminal must be a bool array of shape ({n_states},), "
                f"got dtype {terminal.dtype} shape {terminal.shape}"
            )
        if not 0.0 <= float(self.gamma) < 1.0:
            raise ValueError(f"gamma must be in [0, 1), got {self.gamma}")
        object.__setattr__(self, "P", P)
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "gamma", float(self.gamma))
        object.__setattr__(self, "terminal", terminal.copy())
        _check_probabilities(self.p_rows, self.n_actions)
        _check_finite(self.r_rows, "R")

    @property
    def n_states(self) -> int:
        """The number of states ``S``."""
        return self.terminal.shape[0]

    @property
    def n_actions(self) -> int:
        """The number of actions ``A``."""
        return self.P.shape[0] // self.n_states if self.is_sparse else self.P.shape[1]

    @property
    def is_sparse(self) -> bool:
        """Whether the model is stored in the sparse ``(S*A, S)`` form."""
        return is_sparse(self.P)

    @property
    def p_rows(self) -> Matrix:
        """``P`` in row form ``(S*A, S)`` (a view for the dense form)."""
        return self.P if self.is_sparse else self.P.reshape(-1, self.n_states)

    @property
    def r_rows(self) -> Matrix:
        """``R`` in row form ``(S*A, S)`` (a view for the dense form)."""
        return self.R if self.is_sparse else self.R.reshape(-1, self.n_states)

    def __repr__(self) -> str:
        form = "sparse" if self.is_sparse else "dense"
        return (
            f"FiniteMDP(S={self.n_states}, A={self.n_actions}, gamma={self.gamma}, "
            f"terminal={int(self.terminal.sum())}, {form})"
        )


def expected_reward(mdp: FiniteMDP) -> np.ndarray:
    """The expected one-step reward ``r[s, a] = sum_s' P[s, a, s'] R[s, a, s']``.

    Args:
        mdp: The model.

    Returns:
        Float array ``[S, A]``.

    """
    return row_sum(multiply(mdp.p_rows, mdp.r_rows)).reshape(mdp.n_states, mdp.n_actions)


def q_values(mdp: FiniteMDP, tol: float = 1e-10, max_sweeps: int = 100_000) -> np.ndarray:
    """Optimal Q-values by (vectorised, synchronous) value iteration from ``V = 0``.

    Each sweep computes ``Q = r + gamma * P V`` and ``V' = max_a Q`` (0 at terminal
    states). Stopping criterion: ``max|V' - V| * gamma / (1 - gamma) < tol``. That is the
    contraction bound, so the returned Q satisfies ``max|Q - Q*| < tol``. It also stops
    when a sweep changes V by no more than float64 rounding (16 ulps of ``max|V|``), which
    caps the attainable accuracy for a ``tol`` below that.

    Args:
        mdp: The model (dense or sparse).
        tol: Bound on the sup-norm error of the returned Q-values.
        max_sweeps: Safety limit on the number of sweeps.

    Returns:
        Float array ``[S, A]``; rows of terminal states are 0.

    Raises:
        ValueError: If ``tol`` is not positive.
        RuntimeError: If the criterion is not met within ``max_sweeps`` sweeps.

    """
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol}")
    n_states, n_actions, gamma = mdp.n_states, mdp.n_actions, mdp.gamma
    # Action-major rows (a*S + s): the max over actions is then over contiguous blocks,
    # several times faster than numpy's max along a short last axis.
    by_action = (np.arange(n_actions)[:, None] + n_actions * np.arange(n_states)).ravel()
    discounted_p = mdp.p_rows[by_action] * gamma
    reward = expected_reward(mdp).T.ravel()
    terminal = np.flatnonzero(mdp.terminal)
    threshold = tol * (1.0 - gamma) / gamma if gamma > 0 else np.inf
    v = np.zeros(n_states)
    for _ in range(max_sweeps):
        q = (discounted_p @ v + reward).reshape(n_actions, n_states)
        v_next = q.max(axis=0)
        v_next[terminal] = 0.0
        change = float(np.max(np.abs(v_next - v)))
        v = v_next
        if change < threshold or change <= _rounding(v):
            q[:, terminal] = 0.0
            return np.ascontiguousarray(q.T)
    raise RuntimeError(f"value iteration did not reach tol={tol} in {max_sweeps} sweeps")


def _rounding(v: np.ndarray) -> float:
    """A change of V this small is float64 rounding noise, not progress."""
    return _ROUNDING_ULPS * float(np.finfo(float).eps) * float(np.max(np.abs(v)))


def to_sparse(mdp: FiniteMDP) -> FiniteMDP:
    """The same model in sparse ``(S*A, S)`` form."""
    return FiniteMDP(
        P=sp.csr_array(mdp.p_rows),
        R=sp.csr_array(mdp.r_rows),
        gamma=mdp.gamma,
        terminal=mdp.terminal,
    )


def to_dense(mdp: FiniteMDP) -> FiniteMDP:
    """The same model in dense ``[S, A, S]`` form."""
    shape = (mdp.n_states, mdp.n_actions, mdp.n_states)
    p, r = (x.toarray() if sp.issparse(x) else x for x in (mdp.p_rows, mdp.r_rows))
    return FiniteMDP(P=p.reshape(shape), R=r.reshape(shape), gamma=mdp.gamma, terminal=mdp.terminal)


def disjoint_union(mdps: Sequence[FiniteMDP]) -> FiniteMDP:
    """The MDP made of independent copies of ``mdps`` side by side (sparse form).

    The states of ``mdps[k]`` follow those of ``mdps[k-1]``. No transition links two parts,
    so every part keeps its Q-values; solving the union solves all parts in one go.

    Args:
        mdps: Models with the same number of actions and the same ``gamma``.

    Returns:
        A sparse :class:`FiniteMDP` with ``sum(m.n_states)`` states.

    Raises:
        ValueError: If ``mdps`` is empty or the parts differ in actions or ``gamma``.

    """
    if not mdps:
        raise ValueError("disjoint_union needs at least one MDP")
    if len({(m.n_actions, m.gamma) for m in mdps}) != 1:
        raise ValueError("disjoint_union needs MDPs with equal n_actions and gamma")
    return FiniteMDP(
        P=sp.block_diag([to_sparse(m).P for m in mdps], format="csr"),
        R=sp.block_diag([to_sparse(m).R for m in mdps], format="csr"),
        gamma=mdps[0].gamma,
        terminal=np.concatenate([m.terminal for m in mdps]),
    )


def _as_dense(x: object, name: str) -> np.ndarray:
    array = np.asarray(x, dtype=float)
    if array.ndim != 3 or 0 in array.shape:
        raise ValueError(f"{name} must be a non-empty array of shape [S, A, S], got {array.shape}")
    return array


def _as_csr(x: sp.spmatrix | sp.sparray) -> sp.csr_array:
    matrix = sp.csr_array(x, dtype=float, copy=True)
    matrix.sum_duplicates()
    return matrix


def _values(x: Matrix) -> np.ndarray:
    return x.data if is_sparse(x) else x


def _check_finite(x: Matrix, name: str) -> None:
    if not np.all(np.isfinite(_values(x))):
        raise ValueError(f"{name} contains non-finite values")


def _check_probabilities(p_rows: Matrix, n_actions: int) -> None:
    _check_finite(p_rows, "P")
    if np.any(_values(p_rows) < 0):
        raise ValueError("P contains negative probabilities")
    sums = row_sum(p_rows)
    bad = np.flatnonzero(np.abs(sums - 1.0) > ROW_SUM_TOL)
    if bad.size:
        s, a = divmod(int(bad[0]), n_actions)
        raise ValueError(
            f"rows of P must sum to 1 (within {ROW_SUM_TOL}); "
            f"P[{s}, {a}, :] sums to {sums[bad[0]]:.12g} ({bad.size} bad rows)"
        )
