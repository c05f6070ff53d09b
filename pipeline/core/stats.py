"""Statistics of the Hypothesis 2 verdict: paired tests and bootstrap intervals (pure numpy).

* :func:`mcnemar_exact`: the exact (binomial) McNemar test of paired successes.
* :func:`hierarchical_bootstrap`: CI of a mean paired difference with seeds resampled
  within each arena and starts within each seed (arenas weigh equally).
* :func:`shared_start_bootstrap`: the same when every seed of an arena is measured on the
  same starts: a replicate resamples the seeds and, once for all of them, the starts.
* :func:`seed_bootstrap`: CI of any statistic of per-seed values paired by seed (seeds
  resampled together across the samples, e.g. a ratio of two learners' means).
* :func:`spearman_ci`: Spearman's rank correlation with a bootstrap CI over the pairs.
* :func:`iqm` and :func:`stratified_bootstrap_iqm`: the interquartile mean over units and
  its CI with units resampled within their arena (as rliable does for runs within tasks).
"""

from collections.abc import Callable, Mapping, Sequence
from math import comb

import numpy as np
from scipy.stats import spearmanr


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


def shared_start_bootstrap(
    diffs: Mapping[str, np.ndarray],
    rng: np.random.Generator,
    replicates: int,
    level: float,
    chunk: int = 250,
) -> tuple[float, float, float]:
    """``(mean, lo, hi)`` of the mean paired difference, seeds measured on shared starts.

    ``diffs[arena]`` is ``(seeds, starts)``: row ``i`` the per-start differences of seed
    ``i``, column ``j`` the same start for every seed. A replicate resamples, in every
    arena, the seeds (rows) with replacement and the starts (columns) with replacement
    *once*, so a start that all seeds share counts as one draw, not as one per seed; the
    statistic is the mean over arenas of the mean of the resampled block.

    Raises:
        ValueError: for an arena whose array is not 2-D or has no seed or no start.

    """
    for arena, d in diffs.items():
        if np.ndim(d) != 2 or 0 in np.shape(d):
            raise ValueError(
                f"{arena}: the differences must be (seeds, shared starts), got {np.shape(d)}"
            )
    point = float(np.mean([np.mean(d) for d in diffs.values()]))
    total = np.zeros(replicates)
    for d in diffs.values():
        d = np.asarray(d, dtype=np.float64)
        n_seeds, n_starts = d.shape
        for lo in range(0, replicates, chunk):
            r = min(chunk, replicates - lo)
            cols = rng.integers(0, n_starts, (r, n_starts))
            rows = rng.integers(0, n_seeds, (r, n_seeds))
            per_seed = d[:, cols].mean(axis=2)  # (seeds, r): each seed on the drawn starts
            total[lo : lo + r] += np.take_along_axis(per_seed.T, rows, axis=1).mean(axis=1)
    total /= len(diffs)
    alpha = (1 - level) / 2
    lo_q, hi_q = np.quantile(total, [alpha, 1 - alpha])
    return point, float(lo_q), float(hi_q)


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


def spearman_ci(
    x: np.ndarray, y: np.ndarray, rng: np.random.Generator, replicates: int, level: float
) -> tuple[float, float, float]:
    """``(rho, lo, hi)``: Spearman's rho of the pairs ``(x_i, y_i)`` and its percentile CI.

    A replicate resamples the pairs; replicates where one side is constant are left out.

    Raises:
        ValueError: for fewer than three pairs or arrays of different lengths.

    """
    x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
    if len(x) != len(y) or len(x) < 3:
        raise ValueError(f"spearman_ci needs >= 3 pairs of equal length, got {len(x)}, {len(y)}")
    rho = float(spearmanr(x, y).statistic)
    stats = []
    for _ in range(replicates):
        i = rng.integers(0, len(x), len(x))
        if np.ptp(x[i]) > 0 and np.ptp(y[i]) > 0:
            stats.append(float(spearmanr(x[i], y[i]).statistic))
    alpha = (1 - level) / 2
    lo, hi = np.quantile(stats, [alpha, 1 - alpha]) if stats else (np.nan, np.nan)
    return rho, float(lo), float(hi)


def seed_bootstrap(
    stat: Callable[..., float],
    samples: Sequence[np.ndarray],
    rng: np.random.Generator,
    replicates: int,
    level: float,
) -> tuple[float, float, float]:
    """``(stat, lo, hi)``: ``stat(*samples)`` and its ``level`` percentile CI over seeds.

    Every sample holds one value per seed, in the same seed order; a replicate draws the
    seeds with replacement once and takes the same draw from every sample (paired).

    Raises:
        ValueError: for samples of different lengths or none.

    """
    arrays = [np.asarray(x, dtype=np.float64) for x in samples]
    n = {len(a) for a in arrays}
    if len(n) != 1 or 0 in n:
        raise ValueError(f"seed_bootstrap needs samples of one non-zero length, got {sorted(n)}")
    idx = rng.integers(0, n.pop(), (replicates, len(arrays[0])))
    stats = np.array([stat(*(a[i] for a in arrays)) for i in idx])
    alpha = (1 - level) / 2
    lo, hi = np.quantile(stats, [alpha, 1 - alpha])
    return float(stat(*arrays)), float(lo), float(hi)
