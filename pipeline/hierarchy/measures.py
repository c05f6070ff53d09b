"""The measures of a learner against the steps it took (Taylor & Stone 2009): pure numpy.

A learning curve is greedy success on fixed starts at fixed environment steps.
:func:`steps_to` is the first step whose success reaches the threshold (a run that never
gets there counts as the whole budget), :func:`auc` the area under the curve over the
budget divided by the budget, with the success of a point held back to the one before
it (the first point's back to step 0): the mean success over the run, 1 for a run that
succeeds from the start.
"""

import numpy as np


def steps_to(steps: np.ndarray, success: np.ndarray, threshold: float, budget: int) -> float:
    """The first of ``steps`` whose ``success`` is at least ``threshold``, else ``budget``."""
    hit = np.flatnonzero(np.asarray(success) >= threshold)
    return float(np.asarray(steps)[hit[0]]) if len(hit) else float(budget)


def auc(steps: np.ndarray, success: np.ndarray, budget: int) -> float:
    """Area under the curve over ``[0, budget]`` (see the module docstring), in [0, 1].

    Each point's success stands for the steps since the point before it; past the last
    point, the last success stands until ``budget``.
    """
    steps, success = np.asarray(steps, dtype=np.float64), np.asarray(success, dtype=np.float64)
    edges = np.concatenate([[0.0], np.minimum(steps, budget)])
    area = float(np.sum(np.diff(edges) * success)) + (budget - edges[-1]) * success[-1]
    return area / budget


def ratio_of_means(num: np.ndarray, den: np.ndarray) -> float:
    """``mean(num) / mean(den)`` (the speed-up of steps to threshold, paired by seed)."""
    return float(np.mean(num) / np.mean(den))


def option_preference(
    q: np.ndarray, in_skill: np.ndarray, n_actions: int, q_init: float
) -> tuple[float, float]:
    """How the high level's Q-table ranks its options against the primitives.

    Over the skill states the run updated (a row no longer all ``q_init``):
    ``(share, gap)``: the share whose greedy choice is an option, and the mean of the best
    option's Q minus the best primitive's. NaN when the run updated no skill state.
    """
    rows = in_skill & np.any(q != q_init, axis=1)
    if not rows.any():
        return float("nan"), float("nan")
    best_option = q[rows, n_actions:].max(axis=1)
    best_primitive = q[rows, :n_actions].max(axis=1)
    return float(np.mean(best_option > best_primitive)), float(
        np.mean(best_option - best_primitive)
    )
