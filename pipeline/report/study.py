"""The study's report: figures like the paper's and tables of the numbers, from the artefacts.

Pure plotters; :mod:`pipeline.report.index` wires them and writes ``reports/index.md``
(its readers and tables: :mod:`pipeline.report.tables`). Nothing here runs a simulator.
"""

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.arena.figures import MAX_WIDTH_IN, draw_layout, plot_success  # noqa: E402
from pipeline.arena.layout import Layout  # noqa: E402
from pipeline.skills.figures import RULE_TITLES  # noqa: E402


def panel_width(count: int, widest: float, besides: float = 0.0) -> float:
    """The width (in) of each of ``count`` panels side by side.

    ``widest``, or less, so that the panels and ``besides`` inches of other things (labels,
    colour bars) fit in :data:`MAX_WIDTH_IN`.
    """
    return min(widest, (MAX_WIDTH_IN - besides) / count)


def arenas_figure(layouts: Sequence[Layout], k_min: float) -> plt.Figure:
    """Fig. 1: the arenas side by side (start region dashed green, light gold)."""
    width = panel_width(len(layouts), 3.6)
    fig, axes = plt.subplots(
        1, len(layouts), figsize=(width * len(layouts), width + 0.2), squeeze=False
    )
    for ax, layout in zip(axes[0], layouts, strict=True):
        draw_layout(ax, layout, k_min)
        ax.set_title(layout.name, fontsize=10)
    return fig


def image_grid(
    images: Mapping[tuple[str, str], Path], rows: Sequence[str], cols: Sequence[str], title: str
) -> plt.Figure:
    """PNG figures of the stages tiled rows x cols (``images[(row, col)]``; missing: a note).

    A tile is 3.8 in high, or narrower than that so that the figure fits in
    :data:`MAX_WIDTH_IN`.
    """
    pictures = {key: mpimg.imread(path) for key, path in images.items() if path.is_file()}
    height, width = next(iter(pictures.values())).shape[:2] if pictures else (1, 1)
    cell = panel_width(len(cols), 3.8 * width / height, besides=0.3)  # the row labels
    fig, axes = plt.subplots(
        len(rows),
        len(cols),
        figsize=(cell * len(cols), cell * height / width * len(rows) + 0.4),
        squeeze=False,
    )
    for (i, row), (j, col) in ((r, c) for r in enumerate(rows) for c in enumerate(cols)):
        ax = axes[i][j]
        ax.axis("off")
        if (row, col) in pictures:
            ax.imshow(pictures[(row, col)])
        else:
            ax.text(0.5, 0.5, f"{row} / {col}: not run", ha="center", va="center")
        if j == 0:
            ax.text(-0.02, 0.5, row, rotation=90, ha="right", va="center", transform=ax.transAxes)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig


def subsample(count: int, most: int, seed: int) -> np.ndarray:
    """Sorted indices of at most ``most`` of ``count`` items (seeded, uniform)."""
    if count <= most:
        return np.arange(count)
    return np.sort(np.random.default_rng(seed).choice(count, most, replace=False))


def skill_rf_grid(
    layouts: Mapping[str, Layout],
    k_min: float,
    exits: Mapping[tuple[str, str], tuple[np.ndarray, Mapping[str, np.ndarray]]],
    max_dots: int,
    seed: int = 0,
) -> plt.Figure:
    """Fig. 3: a dot where the robot left the skill, coloured by the reward R' pays there.

    Args:
        layouts: Arena name -> layout, one column each, in this order.
        k_min: Radius of the light's disc.
        exits: ``(case, arena)`` -> ``(xy, {rule: reward})`` of the exits the extract stage
            observed (:func:`read_exits`). A case (``"dqn / near_obstacle"``) has a row per
            rule; its rules share one colour scale per arena (lighter = higher).
        max_dots: At most this many exits are drawn per panel (a seeded subsample).
        seed: Seed of the subsample.

    """
    cases = list(dict.fromkeys(case for case, _ in exits))
    rules = list(next(iter(exits.values()))[1])
    n_rows = len(cases) * len(rules)
    side = panel_width(len(layouts), 3.0, besides=0.7 * len(layouts) + 0.5)  # bars, labels
    fig, axes = plt.subplots(
        n_rows,
        len(layouts),
        figsize=(len(layouts) * (side + 0.7) + 0.5, n_rows * (side + 0.3) + 0.5),
        squeeze=False,
        layout="constrained",
    )
    for j, (arena, layout) in enumerate(layouts.items()):
        for c, case in enumerate(cases):
            column = axes[c * len(rules) : (c + 1) * len(rules), j]
            for ax in column:
                draw_layout(ax, layout, k_min)
            if (case, arena) in exits:
                draw_exits(fig, column, exits[(case, arena)], max_dots, seed)
            column[0].set_title(arena, fontsize=10)
    for i, (case, rule) in enumerate((case, rule) for case in cases for rule in rules):
        axes[i][0].set_ylabel(f"{case}\n{RULE_TITLES.get(rule, rule)}", fontsize=9)
    fig.suptitle("Fig. 3: skill RF at the exits of M' (lighter = higher reward)", fontsize=11)
    return fig


def draw_exits(
    fig: plt.Figure,
    column: Sequence[plt.Axes],
    exits: tuple[np.ndarray, Mapping[str, np.ndarray]],
    max_dots: int,
    seed: int,
) -> None:
    """One case's exits in one arena: a panel per rule, one shared colour bar."""
    xy, rewards = exits
    keep = subsample(len(xy), max_dots, seed)
    values = np.concatenate([np.asarray(v)[keep] for v in rewards.values()])
    lo, hi = np.percentile(values, [1, 99]) if values.size else (0.0, 1.0)
    for ax, value in zip(column, rewards.values(), strict=True):
        dots = ax.scatter(
            xy[keep, 0], xy[keep, 1], c=np.asarray(value)[keep], cmap="viridis", vmin=lo,
            vmax=max(hi, lo + 1e-9), s=5, linewidths=0, zorder=3,
        )  # fmt: skip
    column[-1].set_xlabel(f"{len(keep)} of {len(xy)} exits drawn", fontsize=8)
    bar = fig.colorbar(dots, ax=list(column), shrink=0.9, aspect=40, pad=0.02)
    bar.set_label("R' paid on leaving the skill", fontsize=8)
    bar.ax.tick_params(labelsize=8)


def curves_figure(
    curves: Mapping[tuple[str, str], Sequence[Mapping[str, float]]],
    arenas: Sequence[str],
    agents: Sequence[str],
) -> plt.Figure:
    """Learning curves: one panel per arena, training and greedy success of every agent."""
    width = panel_width(len(arenas), 4.2)
    fig, axes = plt.subplots(1, len(arenas), figsize=(width * len(arenas), 3.2), squeeze=False)
    for ax, arena in zip(axes[0], arenas, strict=True):
        for n, agent in enumerate(agents):
            rows = curves.get((arena, agent), [])
            plot_success(ax, rows, agent, f"{agent}, greedy", color=f"C{n}")
        ax.set_title(arena, fontsize=10)
        ax.set_xlabel("robot-steps")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success rate")
    axes[0][0].legend(fontsize=7, loc="lower right")
    return fig


#: column -> (label, verify.json key with ``{rule}``) of the agreement figure and table.
AGREEMENT_BARS = {
    "agreement_visited": ("learned, visited", "skill/{rule}/agreement_visited"),
    "agreement_uniform": ("learned, uniform", "skill/{rule}/agreement_uniform"),
    "exact_agreement_visited": ("exact model, visited", "skill/exact/{rule}/agreement_visited"),
    "composite_success": ("composite success", "skill/{rule}/composite_success"),
}


def agreement_rows(
    verify: Mapping[tuple[str, str, str], Mapping[str, float]], rules: Sequence[str]
) -> list[dict[str, Any]]:
    """One row per arena x agent x skill x rule with the verify figures (for tables, CSV)."""
    rows = []
    for (arena, agent, skill), metrics in verify.items():
        for rule in rules:
            row: dict[str, Any] = {
                "case": f"{arena}/{agent}/{skill}/{rule}",
                "arena": arena,
                "agent": agent,
                "skill": skill,
                "rule": rule,
            }
            for column, (_, key) in AGREEMENT_BARS.items():
                row[column] = metrics.get(key.format(rule=rule), float("nan"))
            row["pi_m_success"] = metrics.get("skill/pi_m_success", float("nan"))
            rows.append(row)
    return rows


def mark_missing(ax: plt.Axes, xs: Sequence[float], values: Sequence[float], color: Any) -> None:
    """``n/a`` upright where a bar has no value (NaN), so that its gap does not read as 0."""
    for x, value in zip(xs, values, strict=True):
        if np.isnan(value):
            ax.text(
                x, 0.02, "n/a", rotation=90, ha="center", va="bottom", fontsize=8,
                fontweight="bold", color=color,
            )  # fmt: skip


def case_labels(rows: Sequence[Mapping[str, Any]]) -> tuple[list[str], str]:
    """Tick labels of the cases, a line per part, and the states they are compared on.

    A skill that every case shares goes into the second (``"near_obstacle states"``)
    instead of under every case.
    """
    skills = sorted({r["skill"] for r in rows})
    if len(skills) > 1:
        return [r["case"].replace("/", "\n") for r in rows], "skill states"
    labels = ["\n".join((r["arena"], r["agent"], r["rule"])) for r in rows]
    return labels, f"{skills[0]} states"


def agreement_figure(rows: Sequence[Mapping[str, Any]]) -> plt.Figure:
    """Grouped bars per arena/agent/skill/rule: agreements and composite success.

    A figure a case has no value of (a DQN has no exact model) is marked ``n/a``.
    """
    fig, ax = plt.subplots(figsize=(min(MAX_WIDTH_IN, max(6.0, 1.3 * len(rows))), 3.6))
    width = 0.8 / len(AGREEMENT_BARS)
    x = np.arange(len(rows))
    for n, (column, (label, _)) in enumerate(AGREEMENT_BARS.items()):
        values = [r[column] for r in rows]
        bars = ax.bar(x + (n - 1.5) * width, values, width, label=label)
        mark_missing(ax, x + (n - 1.5) * width, values, bars.patches[0].get_facecolor())
    ax.plot(
        x + 1.5 * width,
        [r["pi_m_success"] for r in rows],
        "k_",
        ms=14,
        mew=2,
        label="pi_M success",
    )
    ax.axhline(0.95, color="black", lw=0.8, ls=":", label="0.95")
    labels, where = case_labels(rows)
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("fraction")
    ax.set_title(f"Hypothesis 2: pi_M' vs pi_M on the {where}", fontsize=10)
    ax.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.25))
    return fig
