"""The report's readers of the artefacts, and its tables (Markdown, and the HTML page).

A missing or corrupt artefact is one line naming the stage to run.
"""

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.core.io import load_json, load_npz


def read_json(path: Path) -> dict[str, Any]:
    """A stage's JSON output; a missing or corrupt one names the stage to run."""
    return load_json(path)


def read_curve(path: Path) -> list[dict[str, float]]:
    """A ``learning_curve.csv`` as rows of floats."""
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: run the train stage (dvc repro train)")
    with path.open(newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def read_exits(path: Path, rules: Sequence[str]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The exits of M' in an extract stage's ``skill_rf.npz``: ``(xy, {rule: reward})``."""
    _, arrays = load_npz(path)
    return arrays["exit_pose_next"][:, :2], {rule: arrays[f"exit_reward_{rule}"] for rule in rules}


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
