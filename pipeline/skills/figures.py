"""Fig. 3 of the paper: the skill RF as dots at the final states of M', coloured by reward."""

from collections.abc import Mapping

import numpy as np

from pipeline.arena.layout import Layout
from pipeline.plots import draw_layout, plt

#: Panel titles of the exit rules.
RULE_TITLES = {
    "paper": "eq. 3: $Q_M(s, a)$",
    "exit_value": r"exit_value: $r + \gamma V_M(s')$",
}


def skill_rf_figure(
    layout: Layout,
    k_min: float,
    exit_xy: np.ndarray,
    rewards: Mapping[str, np.ndarray],
    title: str,
    max_dots: int = 3000,
    seed: int = 0,
) -> plt.Figure:
    """One panel per rule: a dot where the robot left the skill, lighter = higher reward.

    Args:
        layout: The arena.
        k_min: Radius of the light's disc.
        exit_xy: (E, 2) positions after each observed exit transition (final states of M').
        rewards: Rule name -> (E,) exit reward paid on that transition.
        title: Figure title.
        max_dots: At most this many exits are drawn (a seeded uniform subsample).
        seed: Seed of the subsample.

    """
    n = len(exit_xy)
    keep = np.arange(n)
    if n > max_dots:
        keep = np.sort(np.random.default_rng(seed).choice(n, max_dots, replace=False))
    values = np.concatenate([np.asarray(v)[keep] for v in rewards.values()])
    lo, hi = np.percentile(values, [1, 99]) if values.size else (0.0, 1.0)
    fig, axes = plt.subplots(1, len(rewards), figsize=(4.3 * len(rewards) + 0.8, 4.6))
    axes = np.atleast_1d(axes)
    dots = None
    for ax, (rule, value) in zip(axes, rewards.items(), strict=True):
        draw_layout(ax, layout, k_min)
        dots = ax.scatter(
            exit_xy[keep, 0],
            exit_xy[keep, 1],
            c=np.asarray(value)[keep],
            cmap="viridis",
            vmin=lo,
            vmax=max(hi, lo + 1e-9),
            s=6,
            linewidths=0,
            zorder=3,
        )
        ax.set_title(RULE_TITLES.get(rule, rule), fontsize=10)
    if dots is not None:
        bar = fig.colorbar(dots, ax=list(axes), shrink=0.8, pad=0.02)
        bar.set_label("reward on leaving the skill (lighter = higher)")
    fig.suptitle(f"{title}: {len(keep)} of {n} exits", fontsize=10)
    return fig
