"""Statistics of the Hypothesis 2 verdict: paired tests and bootstrap intervals (pure numpy).

* :func:`mcnemar_exact`: the exact (binomial) McNemar test of paired successes.
* :func:`hierarchical_bootstrap`: CI of a mean paired difference with seeds resampled
  within each arena and starts within each seed (arenas weigh equally).
* :func:`iqm` and :func:`stratified_bootstrap_iqm`: the interquartile mean over units and
  its CI with units resampled within their arena (as rliable does for runs within tasks).
"""

from collections.abc import Mapping, Sequence
from math import comb

import numpy as np


def mcnemar_exact(b: int, c: int) -> float:
    """Two-sided exact McNemar p-value of ``b`` and ``c`` discordant pairs.

    Under H0 each discordant pair goes either way with probability 1/2:
    ``p = min(1, 2 * P(Binomial(b + c, 1/2) <= min(b, c)))`` (1 when there is none).
    """
    n, k = b + c, min(b, c)
    if n == 0:
        return 1.0
    tail = sum(comb(n, i) for i in range(k + 1)) / 2**n
    return min(1.0, 2 * tail)


def discordant(success_a: np.ndarray, success_b: np.ndarray) -> tuple[int, int]:
    """``(b, c)``: starts where only A succeeds, where only B succeeds."""
    a, b = np.asarray(success_a, bool), np.asarray(success_b, bool)
    return int(np.sum(a & ~b)), int(np.sum(~a & b))


def hierarchical_bootstrap(
    diffs: Mapping[str, Sequence[np.ndarray]],
    rng: np.random.Generator,
    replicates: int,
    level: float,
) -> tuple[float, float, float]:
    """``(mean, lo, hi)`` of the mean paired difference and its ``level`` percentile CI.

    ``diffs[arena]`` lists one array per training seed of per-start differences. A
    replicate resamples, in every arena, the seeds with replacement and then each chosen
    seed's starts with replacement; the statistic is the mean over arenas of the mean over
    the chosen seeds of their start means.
    """
    point = float(np.mean([np.mean([d.mean() for d in seeds]) for seeds in diffs.values()]))
    total = np.zeros(replicates)
    for seeds in diffs.values():
        arena = np.zeros(replicates)
        picks = rng.integers(0, len(seeds), (replicates, len(seeds)))
        for j in range(len(seeds)):
            for i in np.unique(picks[:, j]):
                rows = np.flatnonzero(picks[:, j] == i)
                d = np.asarray(seeds[i], dtype=np.float64)
                idx = rng.integers(0, len(d), (len(rows), len(d)))
                arena[rows] += d[idx].mean(axis=1)
        total += arena / len(seeds)
    total /= len(diffs)
    alpha = (1 - level) / 2
    lo, hi = np.quantile(total, [alpha, 1 - alpha])
    return point, float(lo), float(hi)


def iqm(values: np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50 % (``scipy.stats.trim_mean(x, 0.25)``)."""
    x = np.sort(np.asarray(values, dtype=np.float64))
    cut = int(0.25 * len(x))
    return float(x[cut : len(x) - cut].mean())


def stratified_bootstrap_iqm(
    values: Mapping[str, np.ndarray],
    rng: np.random.Generator,
    replicates: int,
    level: float,
) -> tuple[float, float, float]:
    """``(iqm, lo, hi)`` over all units; CI by resampling units within each arena."""
    pooled = np.concatenate([np.asarray(v, np.float64) for v in values.values()])
    stats = np.empty(replicates)
    for r in range(replicates):
        stats[r] = iqm(np.concatenate([rng.choice(v, len(v)) for v in values.values()]))
    alpha = (1 - level) / 2
    lo, hi = np.quantile(stats, [alpha, 1 - alpha])
    return iqm(pooled), float(lo), float(hi)
