"""Figures in the style of the paper: the arena (Fig. 1) and greedy trajectories (Fig. 2)."""

from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon, Rectangle  # noqa: E402

from pipeline.arena.layout import Layout, Wall  # noqa: E402

#: The widest a report figure is drawn, in inches: 1,344 px at the 120 dpi of
#: :func:`pipeline.core.io.save_figure`, so a page or screen 1,400 px wide shows it whole.
MAX_WIDTH_IN = 11.2


def wall_corners(wall: Wall) -> np.ndarray:
    """The 4 corners (4, 2) of a wall rectangle."""
    c, s = np.cos(wall.yaw), np.sin(wall.yaw)
    along, across = np.array([c, s]) * wall.length / 2, np.array([-s, c]) * wall.thickness / 2
    centre = np.asarray(wall.centre)
    return np.array(
        [
            centre - along - across,
            centre + along - across,
            centre + along + across,
            centre - along + across,
        ]
    )


def draw_layout(ax: plt.Axes, layout: Layout, k_min: float) -> None:
    """Boundary, start region, obstacles, walls and the light onto ``ax``."""
    xmin, ymin, xmax, ymax = layout.boundary
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, lw=1.5, ec="black"))
    s = layout.start
    ax.add_patch(
        Rectangle(
            (s.x[0], s.y[0]),
            s.x[1] - s.x[0],
            s.y[1] - s.y[0],
            fill=True,
            fc="tab:green",
            alpha=0.12,
            ec="tab:green",
            ls="--",
            label="start region",
        )
    )
    for cyl in layout.cylinders:
        ax.add_patch(Circle(cyl.centre, cyl.radius, fc="0.55", ec="black"))
    for wall in layout.walls:
        ax.add_patch(Polygon(wall_corners(wall), closed=True, fc="0.25", ec="black"))
    ax.add_patch(
        Circle(layout.light, k_min, fc="gold", ec="darkorange", lw=1.5, label="light (K_min)")
    )
    ax.set_xlim(xmin - 0.1, xmax + 0.1)
    ax.set_ylim(ymin - 0.1, ymax + 0.1)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def arena_figure(
    layout: Layout,
    k_min: float,
    pose: np.ndarray,
    radius: float,
    sensor_angles: Sequence[float],
    readings: np.ndarray,
) -> plt.Figure:
    """Fig. 1: the layout with the robot at ``pose`` and its proximity rays as measured."""
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    draw_layout(ax, layout, k_min)
    x, y, yaw = pose
    for angle, reading in zip(sensor_angles, readings, strict=True):
        d = np.array([np.cos(yaw + angle), np.sin(yaw + angle)])
        a, b = np.array([x, y]) + d * radius, np.array([x, y]) + d * (radius + reading)
        ax.plot([a[0], b[0]], [a[1], b[1]], color="tab:red", lw=0.8)
        ax.plot(*b, marker="v", color="tab:red", ms=3)
    ax.add_patch(Circle((x, y), radius, fc="tab:blue", ec="navy"))
    ax.plot([x, x + radius * np.cos(yaw)], [y, y + radius * np.sin(yaw)], color="white", lw=1.5)
    ax.set_title(f"arena: {layout.name}")
    ax.legend(loc="lower right", fontsize=7)
    return fig


def trajectories_figure(
    layout: Layout,
    k_min: float,
    trajectories: Sequence[np.ndarray],
    success: Sequence[bool],
    title: str,
) -> plt.Figure:
    """Fig. 2: greedy trajectories (green: reached the light, red: did not)."""
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    draw_layout(ax, layout, k_min)
    for path, ok in zip(trajectories, success, strict=False):
        color = "tab:green" if ok else "tab:red"
        ax.plot(path[:, 0], path[:, 1], color=color, lw=1.0, alpha=0.8)
        ax.plot(path[0, 0], path[0, 1], "o", color=color, ms=3)
    ax.set_title(title, fontsize=9)
    return fig


def plot_success(
    ax: plt.Axes,
    history: Sequence[Mapping[str, float]],
    label: str,
    greedy_label: str,
    color: str | None = None,
) -> None:
    """Training success (solid) and, where scored, greedy validation success (dashed)."""
    steps = [h["step"] for h in history]
    ax.plot(steps, [h["train/success_rate"] for h in history], color=color, label=label)
    greedy = [h.get("train/greedy_success_rate", np.nan) for h in history]
    if not np.all(np.isnan(greedy)):
        ax.plot(steps, greedy, "o--", ms=3, color=color, label=greedy_label)


def learning_curve_figure(history: Sequence[dict[str, float]], title: str) -> plt.Figure:
    """Training success rate and return over steps."""
    fig, ax = plt.subplots(figsize=(5, 3))
    plot_success(ax, history, "train/success_rate", "greedy, validation starts")
    ax.legend(loc="best", fontsize=7)
    ax.set_xlabel("robot-steps")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    return fig


def transfer_figure(
    matrix: dict[str, dict[str, dict[str, float]]],
    trained_in: Sequence[str],
    evaluated_in: Sequence[str],
    episodes: int,
) -> plt.Figure:
    """Heat maps, one per agent: success rate of the policy trained in row i, run in column j.

    ``matrix`` is ``{agent: {trained_in: {evaluated_in: rate}}}``; the framed cells are the
    arena each policy was trained in.
    """
    agents = list(matrix)
    fig, axes = plt.subplots(
        1,
        len(agents),
        figsize=(1.5 + 1.1 * len(evaluated_in) * len(agents), 0.9 + 0.9 * len(trained_in)),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    for n, (ax, agent) in enumerate(zip(axes[0], agents, strict=True)):
        rates = np.array([[matrix[agent][i][j] for j in evaluated_in] for i in trained_in])
        image = ax.imshow(rates, vmin=0.0, vmax=1.0, cmap="RdYlGn")
        for (i, j), rate in np.ndenumerate(rates):
            ax.text(j, i, f"{rate:.2f}", ha="center", va="center", fontsize=9)
        for i, name in enumerate(trained_in):
            if name in evaluated_in:
                j = list(evaluated_in).index(name)
                ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, lw=2, ec="black"))
        ax.set_xticks(range(len(evaluated_in)), evaluated_in, rotation=30, ha="right")
        ax.set_yticks(range(len(trained_in)), trained_in)
        ax.set_xlabel("evaluated in")
        if n == 0:
            ax.set_ylabel("trained in")
        ax.set_title(f"{agent}: success rate ({episodes} starts)", fontsize=9)
    fig.colorbar(image, ax=axes[0].tolist(), shrink=0.8)
    return fig


def layout_figure(layout: Layout, k_min: float, title: str | None = None) -> plt.Figure:
    """An arena's layout alone (a sampled family member): obstacles, start region, light."""
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    draw_layout(ax, layout, k_min)
    ax.set_title(title or f"arena: {layout.name}", fontsize=9)
    ax.legend(loc="lower right", fontsize=7)
    return fig


def optimisation_history_figure(values: Sequence[float | None], title: str) -> plt.Figure:
    """Each trial's objective (None: a failed trial, drawn as an x at 0) and the best so far."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    trial = np.arange(len(values))
    ok = np.array([v is not None for v in values], bool)
    y = np.array([np.nan if v is None else v for v in values], float)
    ax.plot(trial[ok], y[ok], "o", color="tab:blue", label="trial")
    if (~ok).any():
        ax.plot(trial[~ok], np.zeros((~ok).sum()), "x", color="tab:red", label="failed")
    best = np.fmax.accumulate(np.where(ok, y, -np.inf))
    ax.step(trial, np.where(np.isfinite(best), best, np.nan), where="post", color="k",
            label="best so far")  # fmt: skip
    ax.set(xlabel="trial", ylabel="suite success rate", title=title)
    ax.legend(loc="lower right")
    fig.tight_layout()
    return fig


def importance_figure(importance: Mapping[str, float], title: str) -> plt.Figure:
    """A horizontal bar per parameter: its share of the objective's explained variation."""
    names = list(importance)[::-1]
    fig, ax = plt.subplots(figsize=(5, 0.5 + 0.45 * len(names)))
    ax.barh(names, [importance[n] for n in names], color="tab:blue")
    ax.set(xlabel="importance", xlim=(0, 1), title=title)
    fig.tight_layout()
    return fig
