"""The hierarchy's figures: which choice the greedy high level makes where, learning curves."""

from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.arena.discretise import Discretiser  # noqa: E402
from pipeline.arena.episodes import ArenaBatch  # noqa: E402
from pipeline.arena.figures import draw_layout  # noqa: E402
from pipeline.hierarchy.smdp import greedy_choices  # noqa: E402

#: Headings tried at every grid point of the choice map.
HEADINGS = 8


def choice_map(
    batch: ArenaBatch, q: np.ndarray, avail: np.ndarray, disc: Discretiser, cell: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(xy, share)``: free grid points and, per choice, the share of headings taking it.

    Every point ``cell`` apart that is clear of the obstacles by the robot radius is
    sensed at :data:`HEADINGS` headings; ``share`` is ``(points, choices)``.
    """
    layout, robot = batch.layout, batch.robot
    xmin, ymin, xmax, ymax = layout.boundary
    gx, gy = np.meshgrid(
        np.arange(xmin + cell / 2, xmax, cell), np.arange(ymin + cell / 2, ymax, cell)
    )
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    xy = xy[layout.clearance(xy) > robot.radius + 1e-3]
    yaw = np.linspace(-np.pi, np.pi, HEADINGS, endpoint=False)
    poses = np.column_stack([np.repeat(xy, HEADINGS, axis=0), np.tile(yaw, len(xy))])
    picks = np.empty(len(poses), dtype=np.int64)
    k = batch.copies
    for lo in range(0, len(poses), k):
        chunk = poses[lo : lo + k]
        idx = np.arange(len(chunk))
        obs = batch.reset(idx, chunk)[idx]
        s = disc(obs)
        picks[lo : lo + k] = greedy_choices(q[s], avail[s])
    counts = np.zeros((len(xy), avail.shape[1]))
    np.add.at(counts, (np.repeat(np.arange(len(xy)), HEADINGS), picks), 1)
    return xy, counts / HEADINGS


def choice_map_figure(
    batch: ArenaBatch, xy: np.ndarray, share: np.ndarray, names: Sequence[str], title: str
) -> plt.Figure:
    """Each grid point coloured by the option most of its headings take, grey where none does.

    A point counts for an option when the greedy high level picks some option at one or
    more of its :data:`HEADINGS` headings; the colour is the option picked at most of them.
    """
    n_prim = share.shape[1] - len(names)
    options = share[:, n_prim:]
    labels = ["primitive actions only", *(f"option: {n}" for n in names)]
    colours = ["lightgrey", "tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange"]
    top = np.where(options.sum(axis=1) > 0, 1 + np.argmax(options, axis=1), 0)
    fig, ax = plt.subplots(figsize=(4.5, 5.8))
    cell = float(np.min(np.diff(np.unique(xy[:, 0])))) if len(np.unique(xy[:, 0])) > 1 else 0.1
    for g, label in enumerate(labels):
        mine = top == g
        if mine.any():
            ax.scatter(*xy[mine].T, s=(cell * 75) ** 2, marker="s", c=colours[g % len(colours)],
                       label=f"{label} ({mine.mean():.0%})", lw=0)  # fmt: skip
    draw_layout(ax, batch.layout, batch.rf.k_min)
    ax.set_title(title, fontsize=9)
    ax.legend(loc="lower right", fontsize=6, framealpha=0.9)
    return fig


def curves_figure(
    curves: Mapping[str, Sequence[tuple[np.ndarray, np.ndarray]]], threshold: float, title: str
) -> plt.Figure:
    """Greedy success against environment steps: each seed thin, the mean over seeds thick."""
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for i, (name, runs) in enumerate(curves.items()):
        colour = f"C{i}"
        for steps, success in runs:
            ax.plot(steps, success, color=colour, alpha=0.25, lw=0.8)
        n = min(len(s) for s, _ in runs)
        mean = np.mean([succ[:n] for _, succ in runs], axis=0)
        ax.plot(runs[0][0][:n], mean, color=colour, lw=2, label=name)
    ax.axhline(threshold, color="black", ls=":", lw=0.8)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("greedy success (validation starts)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(title, fontsize=9)
    ax.legend(loc="best", fontsize=7)
    return fig
