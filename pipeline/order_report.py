"""The partial order over environments in the report: its Hasse figure and a plain table.

The transfer stage draws :func:`order_figure` from the :class:`~pipeline.order.Order` of
each agent (``order.png``); the report stage turns ``order.json`` into
:func:`order_table`, one plain sentence per pair of arenas.
"""

from collections.abc import Mapping
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pipeline.order import Comparison, Order, levels  # noqa: E402
from pipeline.plots import MAX_WIDTH_IN  # noqa: E402
from pipeline.report import markdown_table  # noqa: E402


def edge_label(c: Comparison, implied: bool, sep: str = " ") -> str:
    """``d [lo, hi]`` of a comparison, two decimals (``implied`` when not measured as ⪰)."""
    return f"{c.d:+.2f}{sep}[{c.lo:+.2f}, {c.hi:+.2f}]" + (f"{sep}(implied)" if implied else "")


def positions(order: Order) -> dict[int, tuple[float, float]]:
    """Where each class sits in the panel (0..1): rows by :func:`~pipeline.order.levels`.

    Classes of one row alternate a little up and down, so that a dashed line between two
    of them does not run through a third.
    """
    rows = levels(len(order.classes), order.hasse)
    xy = {}
    for row in sorted(set(rows)):
        members = [k for k, r in enumerate(rows) if r == row]
        for n, k in enumerate(members):
            wobble = 0.08 * (n % 2 - 0.5) if len(members) > 2 else 0.0
            xy[k] = ((n + 1) / (len(members) + 1), 1 - (row + 0.5) / (max(rows) + 1) + wobble)
    return xy


def incomparable_notes(order: Order) -> list[str]:
    """Two lines per incomparable pair: the numbers of both directions."""
    return [
        line
        for a, b in order.incomparable
        for line in (
            f"{a} | {b}:",
            f"   {a} in {b} {edge_label(order.comparison(a, b), False)};"
            f"  {b} in {a} {edge_label(order.comparison(b, a), False)}",
        )
    ]


def draw_order(ax: plt.Axes, order: Order) -> None:
    """One Hasse diagram onto ``ax`` (see :func:`order_figure`)."""
    xy = positions(order)
    where = {a: k for k, cls in enumerate(order.classes) for a in cls}
    for a, b in order.incomparable:
        ax.annotate(
            "", xy[where[b]], xy[where[a]],
            arrowprops={"arrowstyle": "-", "ls": "--", "color": "0.6", "lw": 1,
                        "connectionstyle": "arc3,rad=0.25", "shrinkA": 12, "shrinkB": 12},
        )  # fmt: skip
    for upper, lower in order.hasse:
        a, b = order.classes[upper][0], order.classes[lower][0]
        (x0, y0), (x1, y1) = xy[upper], xy[lower]
        ax.annotate(
            "", (x1, y1), (x0, y0),
            arrowprops={"arrowstyle": "-|>", "color": "tab:blue", "lw": 1.5,
                        "shrinkA": 12, "shrinkB": 12},
        )  # fmt: skip
        label = edge_label(order.comparison(a, b), (a, b) in order.implied, "\n")
        ax.text((x0 + x1) / 2, (y0 + y1) / 2, label, fontsize=7, ha="center",
                va="center", bbox={"fc": "white", "ec": "none", "alpha": 0.85})  # fmt: skip
    for k, cls in enumerate(order.classes):
        ax.text(*xy[k], " ~ ".join(cls), ha="center", va="center", fontsize=9, zorder=3,
                bbox={"boxstyle": "round", "fc": "lightyellow", "ec": "black"})  # fmt: skip
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_axis_off()


def order_figure(orders: Mapping[str, Order]) -> plt.Figure:
    """Hasse diagrams, one per agent: environments that teach at least as well drawn higher.

    A solid arrow runs from a class to each class it covers, labelled with the paired
    difference ``d [CI]`` of the upper class's policy in the lower class's arena (the first
    member of each); a dashed grey arc joins an incomparable pair, whose numbers (both
    directions) are listed under the panel.
    """
    agents = list(orders)
    rows = max(max(levels(len(o.classes), o.hasse), default=0) for o in orders.values()) + 1
    notes = {agent: incomparable_notes(orders[agent]) for agent in agents}
    lines = max(len(n) for n in notes.values())
    fig, axes = plt.subplots(
        2, len(agents), squeeze=False, layout="constrained",
        figsize=(min(MAX_WIDTH_IN, 0.5 + 5.3 * len(agents)), 1.4 + 1.3 * rows + 0.13 * lines),
        gridspec_kw={"height_ratios": [1.3 * rows, 0.05 + 0.13 * lines]},
    )  # fmt: skip
    for n, agent in enumerate(agents):
        order = orders[agent]
        draw_order(axes[0, n], order)
        axes[0, n].set_title(
            f"{agent}: A above B when pi_A in B >= pi_B - {order.margin:g}\n"
            f"({order.confidence:.0%} CI lower bound, {order.seeds} seeds; edge: d [CI])",
            fontsize=9,
        )
        text = ["incomparable (dashed):", *notes[agent]] if notes[agent] else []
        axes[1, n].text(0, 1, "\n".join(text), fontsize=6.5, va="top", family="monospace")
        axes[1, n].set_axis_off()
    return fig


def ci_cell(c: Mapping[str, Any]) -> str:
    """``d [lo, hi]`` of a comparison record of ``order.json``."""
    return f"{c['d']:+.3f} [{c['lo']:+.3f}, {c['hi']:+.3f}]"


def loss(teacher: str, arena: str, c: Mapping[str, Any], margin: float) -> str:
    """``pi_A loses 0.06 in B``, and whether that is within the margin but not surely so."""
    unsure = " (within the margin on average, not surely)" if c["d"] >= -margin else ""
    return f"pi_{teacher} loses {-c['d']:.2f} in {arena}{unsure}"


def reading(a: str, b: str, pair: Mapping[str, Any], margin: float) -> str:
    """One plain sentence on what training in ``a`` and in ``b`` teach, from the verdict."""
    verdict = pair["verdict"]
    if verdict == f"{a} ~ {b}":
        return f"each teaches what the other does (losses within {margin:g} both ways)"
    if verdict == "incomparable":
        return (
            "each teaches something the other does not: "
            f"{loss(a, b, pair[f'{a} in {b}'], margin)}, {loss(b, a, pair[f'{b} in {a}'], margin)}"
        )
    upper, lower = (a, b) if verdict == f"{a} ⪰ {b}" else (b, a)
    return (
        f"{upper} teaches what {lower} teaches (pi_{upper} as good in {lower}, within "
        f"{margin:g}), not the other way: {loss(lower, upper, pair[f'{lower} in {upper}'], margin)}"
    )


def order_table(orders: Mapping[str, Mapping[str, Any]]) -> str:
    """Per agent of ``order.json``: the Hasse edges in a line, then one row per pair."""
    parts = []
    for agent, record in orders.items():
        edges = [" ~ ".join(e["upper"]) + " ⪰ " + " ~ ".join(e["lower"]) for e in record["hasse"]]
        classes = [" ~ ".join(c) for c in record["classes"] if len(c) > 1]
        rows = [
            {
                "pair": f"{a} / {b}",
                "verdict": pair["verdict"],
                "d: A's policy in B": ci_cell(pair[f"{a} in {b}"]),
                "d: B's policy in A": ci_cell(pair[f"{b} in {a}"]),
                "reading": reading(a, b, pair, record["margin"]),
            }
            for pair in record["pairs"]
            for a, b in [pair["arenas"]]
        ]
        lines = [
            f"**{agent}** ({record['seeds']} seeds): order "
            + ("; ".join(edges) if edges else "none (no arena teaches all another does)")
            + (f"; equivalent: {', '.join(classes)}" if classes else "")
            + (f"; not ordered: {', '.join(record['unordered_targets'])}"
               " (no policy of their own)" if record.get("unordered_targets") else ""),
            "",
            markdown_table(rows, list(rows[0]) if rows else ["pair"]),
        ]  # fmt: skip
        parts.append("\n".join(lines))
    return "\n\n".join(parts)
