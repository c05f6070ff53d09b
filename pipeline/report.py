"""The study's report: figures like the paper's and tables of the numbers, from the artefacts.

Pure readers and plotters; :mod:`pipeline.stages.report` wires them and writes
``reports/index.md``. Nothing here runs a simulator.
"""

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.arena.layout import Layout  # noqa: E402
from pipeline.io import load_json  # noqa: E402
from pipeline.plots import draw_layout, plot_success  # noqa: E402


def read_json(path: Path) -> dict[str, Any]:
    """A stage's JSON output; a missing or corrupt one names the stage to run."""
    return load_json(path)


def read_curve(path: Path) -> list[dict[str, float]]:
    """A ``learning_curve.csv`` as rows of floats."""
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: run the train stage (dvc repro train)")
    with path.open(newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def arenas_figure(layouts: Sequence[Layout], k_min: float) -> plt.Figure:
    """Fig. 1: the arenas side by side (start region dashed green, light gold)."""
    fig, axes = plt.subplots(1, len(layouts), figsize=(3.6 * len(layouts), 3.8), squeeze=False)
    for ax, layout in zip(axes[0], layouts, strict=True):
        draw_layout(ax, layout, k_min)
        ax.set_title(layout.name, fontsize=10)
    return fig


def image_grid(
    images: Mapping[tuple[str, str], Path], rows: Sequence[str], cols: Sequence[str], title: str
) -> plt.Figure:
    """PNG figures of the stages tiled rows x cols (``images[(row, col)]``; missing: a note)."""
    pictures = {key: mpimg.imread(path) for key, path in images.items() if path.is_file()}
    height, width = next(iter(pictures.values())).shape[:2] if pictures else (1, 1)
    cell = 3.8
    fig, axes = plt.subplots(
        len(rows),
        len(cols),
        figsize=(cell * width / height * len(cols), cell * len(rows) + 0.4),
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


def curves_figure(
    curves: Mapping[tuple[str, str], Sequence[Mapping[str, float]]],
    arenas: Sequence[str],
    agents: Sequence[str],
) -> plt.Figure:
    """Learning curves: one panel per arena, training and greedy success of every agent."""
    fig, axes = plt.subplots(1, len(arenas), figsize=(4.2 * len(arenas), 3.2), squeeze=False)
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


def agreement_figure(rows: Sequence[Mapping[str, Any]]) -> plt.Figure:
    """Grouped bars per arena/agent/skill/rule: agreements and composite success."""
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * len(rows)), 3.6))
    width = 0.8 / len(AGREEMENT_BARS)
    x = np.arange(len(rows))
    for n, (column, (label, _)) in enumerate(AGREEMENT_BARS.items()):
        ax.bar(x + (n - 1.5) * width, [r[column] for r in rows], width, label=label)
    ax.plot(
        x + 1.5 * width,
        [r["pi_m_success"] for r in rows],
        "k_",
        ms=14,
        mew=2,
        label="pi_M success",
    )
    ax.axhline(0.95, color="black", lw=0.8, ls=":", label="0.95")
    ax.set_xticks(x, [r["case"].replace("/", "\n") for r in rows], fontsize=7)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("fraction")
    ax.set_title("Hypothesis 2: pi_M' vs pi_M on the skill states", fontsize=10)
    ax.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.25))
    return fig


def fmt(value: Any) -> str:
    """A table cell: 3 decimals for floats, ``n/a`` for NaN."""
    if isinstance(value, float):
        if np.isnan(value):
            return "n/a"
        return f"{value:,.0f}" if value.is_integer() and abs(value) >= 10 else f"{value:.3f}"
    return str(value)


def markdown_table(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    labels: Mapping[str, str] | None = None,
) -> str:
    """A GitHub markdown table of ``columns`` of ``rows`` (headers: ``labels`` or the keys)."""
    head = [(labels or {}).get(c, c) for c in columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(fmt(r.get(c, "")) for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def transfer_table(
    matrix: Mapping[str, Mapping[str, Mapping[str, float]]], arenas: Sequence[str]
) -> str:
    """One markdown table per agent: rows trained in, columns evaluated in (``arenas`` first)."""
    parts = []
    for agent, by_source in matrix.items():
        seen = list(next(iter(by_source.values())))
        targets = [a for a in arenas if a in seen] + sorted(a for a in seen if a not in arenas)
        rows = [{"trained in": src, **by_source[src]} for src in arenas if src in by_source]
        parts.append(f"**{agent}**\n\n" + markdown_table(rows, ["trained in", *targets]))
    return "\n\n".join(parts)


def index_html(markdown_text: str, folder: Path, title: str) -> str:
    """``index.md`` as one self-contained HTML page: its PNG figures embedded as data URIs.

    MLflow's artefact viewer shows HTML as a page (Markdown as plain text), and the page
    opens anywhere without its folder.
    """
    import base64
    import re

    import markdown

    body = markdown.markdown(markdown_text, extensions=["tables"])

    def embed(match: re.Match[str]) -> str:
        path = folder / match.group(1)
        if not path.is_file():
            return match.group(0)
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        return f'src="data:image/png;base64,{data}"'

    body = re.sub(r'src="([^":]+\.png)"', embed, body)
    style = (
        "body{font-family:sans-serif;max-width:1400px;margin:2em auto;padding:0 1em}"
        "img{max-width:100%}table{border-collapse:collapse}"
        "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
    )
    return (
        f'<!DOCTYPE html>\n<html><head><meta charset="utf-8"><title>{title}</title>'
        f"<style>{style}</style></head>\n<body>\n{body}\n</body></html>\n"
    )
