"""Suite scores of trained policies: per training seed, then combined with a CI over seeds.

A policy's suite score is its success rate over all the starts of a suite
(:mod:`pipeline.design.suite`; every layout has the same number of starts, so layouts weigh
equally). :func:`score_train_dir` loads the policy a train stage wrote into its
``out_dir`` (as the transfer stage does) and scores it with the robot and RF it was
trained with; :func:`combine_seeds` gives the mean over training seeds and its percentile
CI from :func:`~pipeline.core.stats.hierarchical_bootstrap` (seeds resampled, then each
chosen seed's starts). From the command line, one line per train run and the combined score::

    python -m pipeline.design.scoring heldout runs/train/obstacles/qlearning-seed{0,1,2}
"""

import argparse
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.agents import registry
from pipeline.core.stats import hierarchical_bootstrap
from pipeline.design.suite import Suite, load_suite, suite_score


@dataclass(frozen=True)
class SuiteScore:
    """Mean suite success rate over training seeds, its CI, and each seed's and layout's rate."""

    mean: float
    lo: float
    hi: float
    level: float
    per_seed: tuple[float, ...]
    per_layout: dict[str, float]  # mean over seeds

    def metrics(self, prefix: str = "suite") -> dict[str, float]:
        """``<prefix>/success_rate`` with ``_lo``/``_hi`` and ``<prefix>/seeds``."""
        return {
            f"{prefix}/success_rate": self.mean,
            f"{prefix}/success_rate_lo": self.lo,
            f"{prefix}/success_rate_hi": self.hi,
            f"{prefix}/seeds": float(len(self.per_seed)),
        }


def score_train_dir(
    train_dir: str | Path, suite: Suite, agent: str = "qlearning"
) -> dict[str, np.ndarray]:
    """:func:`~pipeline.design.suite.suite_score` of the greedy policy trained in ``train_dir``.

    Raises:
        FileNotFoundError: when ``train_dir`` holds no model of ``agent``.

    """
    policy, meta = registry.load_model(registry.get(agent), train_dir)
    return suite_score(policy.act, suite, robot=meta["robot"], rf=meta["rf"])


def success_rate(per_layout: Mapping[str, np.ndarray]) -> float:
    """One seed's suite score: its success rate over every start of every suite layout."""
    return float(np.mean(np.concatenate(list(per_layout.values()))))


def combine_seeds(
    per_seed: Sequence[Mapping[str, np.ndarray]],
    level: float = 0.95,
    replicates: int = 2000,
    seed: int = 0,
) -> SuiteScore:
    """The mean suite score over training seeds and its ``level`` bootstrap CI.

    ``per_seed[s]`` is one seed's :func:`~pipeline.design.suite.suite_score` (the same suite
    for every seed). With one seed the CI covers the starts alone.

    Raises:
        ValueError: without seeds, or when the seeds were scored on different layouts.

    """
    if not per_seed:
        raise ValueError("no training seed to combine: score at least one train run")
    names = list(per_seed[0])
    for s, scores in enumerate(per_seed):
        if list(scores) != names:
            raise ValueError(f"seed {s} was scored on other layouts than seed 0: use one suite")
    flat = [np.concatenate([np.asarray(sc[n], np.float64) for n in names]) for sc in per_seed]
    mean, lo, hi = hierarchical_bootstrap(
        {"suite": flat}, np.random.default_rng(seed), replicates, level
    )
    per_layout = {n: float(np.mean([np.mean(sc[n]) for sc in per_seed])) for n in names}
    return SuiteScore(mean, lo, hi, level, tuple(float(f.mean()) for f in flat), per_layout)


def main(argv: Sequence[str] | None = None) -> None:
    """Score the policies of some train runs on a suite and combine them over their seeds."""
    ap = argparse.ArgumentParser(prog="python -m pipeline.design.scoring", description=main.__doc__)
    ap.add_argument("suite", help="a conf/suite name")
    ap.add_argument("train_dirs", nargs="+", help="train stage out_dirs, one per training seed")
    ap.add_argument("--agent", default="qlearning", help="the agent that trained them")
    args = ap.parse_args(argv)
    try:
        policies = [registry.load_model(registry.get(args.agent), d) for d in args.train_dirs]
        suite = load_suite(args.suite)
    except (ValueError, FileNotFoundError) as e:
        raise SystemExit(f"error: {e}") from None
    per_seed = []
    for path, (policy, meta) in zip(args.train_dirs, policies, strict=True):
        per_seed.append(suite_score(policy.act, suite, robot=meta["robot"], rf=meta["rf"]))
        rate = success_rate(per_seed[-1])
        print(f"{path}: {rate:.3f}", flush=True)
    s = combine_seeds(per_seed)
    n = sum(len(v) for v in per_seed[0].values())
    print(
        f"suite {suite.name} ({len(suite.layouts)} layouts, {n} starts), {len(per_seed)} seeds: "
        f"{s.mean:.3f} [{s.lo:.3f}, {s.hi:.3f}] ({s.level:.0%} CI)"
    )


if __name__ == "__main__":
    main()
