"""The partial order over environments in the report: its Hasse figure and a plain table.

The transfer stage draws :func:`order_figure` from the :class:`~pipeline.transfer.order.Order` of
each agent (``order.png``); the report stage turns ``order.json`` into
:func:`order_table`, one plain sentence per pair of arenas.
"""

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.arena.figures import MAX_WIDTH_IN  # noqa: E402
from pipeline.report.tables import markdown_table  # noqa: E402
from pipeline.transfer.order import Comparison, Order, levels  # noqa: E402


def edge_label(c: Comparison, implied: bool, sep: str = " ") -> str:
    """``d [lo, hi]`` of a comparison, two decimals (``implied`` when not measured as ⪰)."""
    return f"{c.d:+.2f}{sep}[{c.lo:+.2f}, {c.hi:+.2f}]" + (f"{sep}(implied)" if implied else "")


#: Text sizes (points) of the figure: class boxes, edge labels, the notes under a panel.
BOX_PT, EDGE_PT, NOTE_PT = 9, 7, 6.5
#: More incomparable pairs than this are listed under the panel, not drawn as arcs.
MAX_ARCS = 6
MIN_PANEL_IN = 5.3  # a panel's width, inches, when its boxes and notes need less


def box_label(cls: Sequence[str]) -> str:
    """A class's box: its arenas, ``A ~ B``."""
    return " ~ ".join(cls)


def box_width_in(label: str) -> float:
    """About how wide a box is drawn, in inches: 0.55 em a character, padding and a gap."""
    return 0.55 * BOX_PT / 72 * len(label) + 0.35


def panel_width_in(order: Order) -> float:
    """Wide enough for the widest row of boxes side by side and for the longest note line."""
    rows = drawing_rows(order)
    boxes = max(
        sum(box_width_in(box_label(order.classes[k])) for k, r in enumerate(rows) if r == row)
        for row in set(rows)
    )
    notes = max((len(line) for line in incomparable_notes(order)), default=0) * 0.6 * NOTE_PT / 72
    return max(MIN_PANEL_IN, boxes + 0.3, notes + 0.3)


def drawing_rows(order: Order) -> list[int]:
    """Each class's row in the figure, 0 at the top: :func:`~pipeline.transfer.order.levels`.

    A class that no class covers sits just above the highest class it covers instead, so
    that its arrows stay short.
    """
    rows = levels(len(order.classes), order.hasse)
    for k in range(len(order.classes)):
        below = [rows[lower] for upper, lower in order.hasse if upper == k]
        if below and not any(lower == k for _, lower in order.hasse):
            rows[k] = min(below) - 1
    return rows


def positions(order: Order, width_in: float, height_in: float) -> dict[int, tuple[float, float]]:
    """Where each class sits in a panel of ``width_in`` x ``height_in`` (as 0..1 fractions).

    Rows by :func:`drawing_rows`; in a row each box gets room for its label
    (:func:`box_width_in`) and an equal share of the room left. Classes of a row of three or
    more alternate a little up and down, so that a line between two of them does not run
    through a third.
    """
    rows = drawing_rows(order)
    xy = {}
    for row in sorted(set(rows)):
        members = [k for k, r in enumerate(rows) if r == row]
        widths = np.array([box_width_in(box_label(order.classes[k])) for k in members])
        span = max(width_in, widths.sum())
        slots = widths + (span - widths.sum()) / len(members)
        centres = np.cumsum(slots) - slots / 2
        for n, (k, x) in enumerate(zip(members, centres, strict=True)):
            wobble = 0.3 / height_in * (n % 2 - 0.5) if len(members) > 2 else 0.0
            xy[k] = (float(x / span), 1 - (row + 0.5) / (max(rows) + 1) + wobble)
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


def draw_order(ax: plt.Axes, order: Order, width_in: float, height_in: float) -> None:
    """One Hasse diagram onto ``ax`` of ``width_in`` x ``height_in`` (see :func:`order_figure`)."""
    xy, rows = positions(order, width_in, height_in), drawing_rows(order)
    where = {a: k for k, cls in enumerate(order.classes) for a in cls}
    for a, b in order.incomparable if len(order.incomparable) <= MAX_ARCS else []:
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
        # nearer the upper box, where edges meeting in one box are still apart; on a longer
        # edge in the first gap, not on a box of a row between
        t = 0.4 / max(1, rows[lower] - rows[upper])
        ax.text(x0 + t * (x1 - x0), y0 + t * (y1 - y0), label, fontsize=EDGE_PT, ha="center",
                va="center", bbox={"fc": "white", "ec": "none", "alpha": 0.85})  # fmt: skip
    for k, cls in enumerate(order.classes):
        ax.text(*xy[k], box_label(cls), ha="center", va="center", fontsize=BOX_PT, zorder=3,
                bbox={"boxstyle": "round", "fc": "lightyellow", "ec": "black"})  # fmt: skip
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_axis_off()


def order_figure(orders: Mapping[str, Order]) -> plt.Figure:
    """Hasse diagrams, one per agent: environments that teach at least as well drawn higher.

    A solid arrow runs from a class to each class it covers, labelled with the paired
    difference ``d [CI]`` of the upper class's policy in the lower class's arena (the first
    member of each). The numbers of both directions of each incomparable pair are listed
    under the panel; up to :data:`MAX_ARCS` such pairs are also joined by a dashed grey arc
    (more would hide the order). Each panel is as wide as its widest row of boxes needs
    (:func:`panel_width_in`); panels that do not fit the page side by side are stacked.
    """
    agents = list(orders)
    rows = max(max(levels(len(o.classes), o.hasse), default=0) for o in orders.values()) + 1
    notes = {agent: incomparable_notes(orders[agent]) for agent in agents}
    lines = max(len(n) for n in notes.values())
    widths = {agent: panel_width_in(orders[agent]) for agent in agents}
    side_by_side = 0.5 + sum(widths.values()) <= MAX_WIDTH_IN
    cols, blocks = (len(agents), 1) if side_by_side else (1, len(agents))
    width = min(
        MAX_WIDTH_IN, 0.5 + (sum(widths.values()) if side_by_side else max(widths.values()))
    )
    diagram_in, notes_in = 1.3 * rows, 0.05 + 1.25 * NOTE_PT / 72 * lines
    fig, axes = plt.subplots(
        2 * blocks, cols, squeeze=False, layout="constrained",
        figsize=(width, blocks * (1.4 + diagram_in + notes_in)),
        gridspec_kw={"height_ratios": [diagram_in, notes_in] * blocks},
    )  # fmt: skip
    for n, agent in enumerate(agents):
        order = orders[agent]
        row, col = (0, n) if side_by_side else (2 * n, 0)
        panel_in = width / cols - 0.3
        draw_order(axes[row, col], order, panel_in, diagram_in)
        axes[row, col].set_title(
            f"{agent}: A above B when pi_A in B >= pi_B - {order.margin:g}\n"
            f"({order.confidence:.0%} CI lower bound, {order.seeds} seeds; edge: d [CI])",
            fontsize=9,
        )
        drawn = "dashed" if len(order.incomparable) <= MAX_ARCS else "no path between their boxes"
        text = [f"incomparable ({drawn}):", *notes[agent]] if notes[agent] else []
        axes[row + 1, col].text(0, 1, "\n".join(text), fontsize=NOTE_PT, va="top",
                                family="monospace")  # fmt: skip
        axes[row + 1, col].set_axis_off()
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
