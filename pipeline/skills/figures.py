"""Fig. 3 of the paper: the skill RF as dots at the final states of M', coloured by reward."""

from collections.abc import Mapping
from typing import Any

import numpy as np

from pipeline.arena.figures import MAX_WIDTH_IN, draw_layout, plt
from pipeline.arena.layout import Layout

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


def arena_grid(
    layouts: Mapping[str, Layout], k_min: float, panels: Mapping[str, Mapping[str, object]]
) -> tuple[plt.Figure, np.ndarray, list[tuple[plt.Axes, str, str]]]:
    """A panel per arena (columns) x row key (rows) of ``panels[arena][row]``, each arena drawn.

    Returns the figure, its axes and ``(ax, arena, row)`` per panel.
    """
    arenas, rows = list(panels), list(next(iter(panels.values())))
    side = min(3.6, (MAX_WIDTH_IN - 0.8) / len(arenas))  # a colour bar beside them
    fig, axes = plt.subplots(
        len(rows), len(arenas), figsize=(side * len(arenas) + 0.8, side * 0.95 * len(rows)),
        squeeze=False,
    )  # fmt: skip
    cells = []
    for j, arena in enumerate(arenas):
        for i, row in enumerate(rows):
            draw_layout(axes[i, j], layouts[arena], k_min)
            cells.append((axes[i, j], arena, row))
    return fig, axes, cells


def titled(fig: plt.Figure, axes: np.ndarray, dots: Any, label: str, title: str) -> plt.Figure:
    """``fig`` with a colour bar for ``dots`` (if any panel drew some) and its title."""
    if dots is not None:
        bar = fig.colorbar(dots, ax=axes.ravel().tolist(), shrink=0.8, pad=0.02)
        bar.set_label(label)
    fig.suptitle(title, fontsize=10)
    return fig


def loss_figure(
    layouts: Mapping[str, Layout],
    k_min: float,
    visits: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray]]],
    large: float,
    title: str,
) -> plt.Figure:
    """Where pi_M''s action costs pi_M more than ``large``: one panel per arena x policy.

    ``visits[arena][policy]`` is ``(xy, loss)`` of the skill visits of pi_M (all seeds);
    grey dots are every visit, coloured ones those with ``loss > large`` (by the loss).
    """
    fig, axes, cells = arena_grid(layouts, k_min, visits)
    dots = None
    for ax, arena, policy in cells:
        xy, loss = visits[arena][policy]
        ax.scatter(xy[:, 0], xy[:, 1], s=2, c="0.8", linewidths=0, zorder=2)
        big = loss > large
        dots = ax.scatter(
            xy[big, 0], xy[big, 1], c=loss[big], cmap="magma_r", vmin=large,
            vmax=max(large * 4, large + 1e-9), s=9, linewidths=0, zorder=3,
        )  # fmt: skip
        ax.set_title(f"{arena}, {policy}: {big.mean():.1%} > {large:g}", fontsize=9)
    return titled(fig, axes, dots, "one-step loss Q(pose, pi_M) - Q(pose, pi)", title)


def exit_figure(
    layouts: Mapping[str, Layout],
    k_min: float,
    points: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]]],
    title: str,
    clip: float = 20.0,
) -> plt.Figure:
    """Where pi_M' steers from its large-loss visits, and whether R' overpays there.

    ``points[arena][rule]`` is ``(visit_xy, exit_xy, error)``: the visits whose one-step
    loss exceeds ``loss_large`` (black crosses), the exits pi_M' reaches from them in M'
    (dots), and R' paid there minus the exit's value to pi_M (red: overpaid, blue:
    underpaid, clipped at ``clip``).
    """
    fig, axes, cells = arena_grid(layouts, k_min, points)
    dots = None
    for ax, arena, rule in cells:
        visit_xy, exit_xy, error = points[arena][rule]
        ax.scatter(visit_xy[:, 0], visit_xy[:, 1], marker="x", s=10, c="black", lw=0.6)
        dots = ax.scatter(
            exit_xy[:, 0], exit_xy[:, 1], c=np.clip(error, -clip, clip), cmap="coolwarm",
            vmin=-clip, vmax=clip, s=14, edgecolors="0.3", linewidths=0.3, zorder=3,
        )  # fmt: skip
        over = f", {np.mean(error > 1):.0%} overpaid" if len(error) else ""
        ax.set_title(f"{arena}, {rule}{over}", fontsize=9)
    return titled(fig, axes, dots, "R' paid - Q^{pi_M}(exit) by rollout", title)
