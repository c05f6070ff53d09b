"""The report's figures as a reader sees them: whole on a page 1,400 px wide, gaps named.

Every figure is drawn from small hand-made inputs of the study's shape (and of a wider
study, every arena of ``conf/arena``) and saved as the report stage saves it.
"""

import math
import struct
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from pipeline.arena.layout import load_layout
from pipeline.core.config import known_options, load_group
from pipeline.core.io import save_figure
from pipeline.mdp.rules import RULE_NAMES
from pipeline.report.study import (
    agreement_figure,
    agreement_rows,
    arenas_figure,
    curves_figure,
    image_grid,
    skill_rf_grid,
)
from pipeline.skills.figures import exit_figure, loss_figure

PAGE_PX = 1400
AGENTS = ["qlearning", "dqn"]
STUDY_ARENAS = ["obstacles", "wall_hole", "corridor"]
STUDIES = {"the study": STUDY_ARENAS, "every arena": known_options("arena")}


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) in pixels, from the PNG header."""
    return struct.unpack(">II", path.read_bytes()[16:24])


def saved_width(fig: plt.Figure, path: Path) -> int:
    save_figure(path, fig)
    return png_size(path)[0]


def layouts(arenas: list[str]) -> dict:
    return {arena: load_layout(load_group("arena", arena)) for arena in arenas}


def tile(path: Path, inches: tuple[float, float]) -> Path:
    """A stage's figure of this size (a trajectories.png is 4.5 x 4.5 in)."""
    fig, ax = plt.subplots(figsize=inches)
    ax.set_title("obstacles/qlearning/seed 0: 20 greedy runs (success 100% of 200)", fontsize=9)
    save_figure(path, fig)
    return path


def exits(arenas: list[str], rng: np.random.Generator) -> dict:
    """(case, arena) -> (xy, {rule: reward}) of a few hundred exits."""
    return {
        (f"{agent} / near_obstacle", arena): (
            rng.uniform(-2, 2, (400, 2)),
            {rule: rng.uniform(0, 100, 400) for rule in RULE_NAMES},
        )
        for agent in AGENTS
        for arena in arenas
    }


def verify_metrics(arenas: list[str]) -> dict:
    """verify.json of each case; the DQN's has no exact model (no skill/exact/* keys)."""
    metrics = {}
    for arena in arenas:
        for agent in AGENTS:
            m = {f"skill/{rule}/agreement_visited": 0.7 for rule in RULE_NAMES}
            m |= {f"skill/{rule}/agreement_uniform": 0.6 for rule in RULE_NAMES}
            m |= {f"skill/{rule}/composite_success": 0.95 for rule in RULE_NAMES}
            if agent == "qlearning":
                m |= {f"skill/exact/{rule}/agreement_visited": 1.0 for rule in RULE_NAMES}
            metrics[(arena, agent, "near_obstacle")] = m | {"skill/pi_m_success": 1.0}
    return metrics


def curve(steps: int) -> list[dict[str, float]]:
    return [
        {"step": n * steps / 10, "train/success_rate": n / 10, "train/greedy_success_rate": n / 10}
        for n in range(1, 11)
    ]


def h2_losses(arenas: list[str], rng: np.random.Generator) -> dict:
    """``{arena: {policy: (xy, loss)}}`` of 50 skill visits, as the report passes them."""
    policies = [*RULE_NAMES, "floor"]
    return {a: {p: (rng.uniform(0, 4, (50, 2)), rng.exponential(2, 50)) for p in policies}
            for a in arenas}  # fmt: skip


def h2_exits(arenas: list[str], rng: np.random.Generator) -> dict:
    """``{arena: {rule: (visit_xy, exit_xy, paid - worth)}}`` of 10 large-loss visits."""
    return {a: {r: (rng.uniform(0, 4, (10, 2)), rng.uniform(0, 4, (10, 2)), rng.normal(0, 9, 10))
                for r in RULE_NAMES} for a in arenas}  # fmt: skip


@pytest.mark.parametrize("arenas", STUDIES.values(), ids=STUDIES.keys())
def test_every_report_figure_fits_a_page_1400_px_wide(arenas, tmp_path, rng):
    figures = {
        "fig1_arenas": arenas_figure(list(layouts(arenas).values()), 0.2),
        "fig2_trajectories": image_grid(
            {(g, a): tile(tmp_path / f"{g}-{a}.png", (4.5, 4.5)) for g in AGENTS for a in arenas},
            AGENTS,
            arenas,
            "Fig. 2: greedy trajectories",
        ),
        "fig3_skill_rf": skill_rf_grid(layouts(arenas), 0.2, exits(arenas, rng), 3000),
        "learning_curves": curves_figure(
            {(a, g): curve(300_000) for a in arenas for g in AGENTS}, arenas, AGENTS
        ),
        "agreement": agreement_figure(agreement_rows(verify_metrics(arenas), RULE_NAMES)),
        "h2_losses": loss_figure(layouts(arenas), 0.2, h2_losses(arenas, rng), 5.0, "losses"),
        "h2_exits": exit_figure(layouts(arenas), 0.2, h2_exits(arenas, rng), "exits"),
    }
    widths = {name: saved_width(fig, tmp_path / f"{name}.png") for name, fig in figures.items()}
    assert {name: w for name, w in widths.items() if w > PAGE_PX} == {}
    assert min(widths.values()) > 600  # and not shrunk into a thumbnail


def test_wide_tiles_are_shrunk_to_the_page_not_cut_off(tmp_path):
    wide = {(g, a): tile(tmp_path / f"{g}-{a}.png", (9.4, 4.6)) for g in AGENTS for a in "abc"}
    fig = image_grid(wide, AGENTS, list("abc"), "two-panel tiles")
    assert saved_width(fig, tmp_path / "grid.png") <= PAGE_PX
    width, height = png_size(tmp_path / "grid.png")
    assert height < width  # the tiles keep their aspect (2:1 each, 3 across, 2 down)


def test_fig3_has_a_row_per_case_and_rule_a_column_per_arena_and_a_colour_bar_per_pair(rng):
    fig = skill_rf_grid(layouts(STUDY_ARENAS), 0.2, exits(STUDY_ARENAS, rng), max_dots=100)
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == len(AGENTS) * len(RULE_NAMES) * len(STUDY_ARENAS)
    assert len(fig.axes) - len(panels) == len(AGENTS) * len(STUDY_ARENAS)  # rules share one
    assert [ax.get_ylabel().splitlines()[0] for ax in panels[:: len(STUDY_ARENAS)]] == [
        f"{agent} / near_obstacle" for agent in AGENTS for _ in RULE_NAMES
    ]
    assert {ax.get_xlabel() for ax in panels if ax.get_xlabel()} == {"100 of 400 exits drawn"}
    plt.close(fig)


def test_a_bar_without_a_value_is_marked_n_a_instead_of_reading_as_zero():
    rows = agreement_rows(verify_metrics(["obstacles"]), RULE_NAMES)
    assert [math.isnan(r["exact_agreement_visited"]) for r in rows] == [False, False, True, True]
    fig = agreement_figure(rows)
    (ax,) = fig.axes
    marks = [t for t in ax.texts if t.get_text() == "n/a"]
    assert len(marks) == 2  # the DQN's exact model, under both rules
    assert sorted(round(t.get_position()[0]) for t in marks) == [2, 3]  # rows 2 and 3
    plt.close(fig)


def test_a_skill_every_case_shares_is_named_once_in_the_title_not_under_each_case():
    rows = agreement_rows(verify_metrics(["obstacles"]), RULE_NAMES)
    fig = agreement_figure(rows)
    (ax,) = fig.axes
    assert ax.get_title() == "Hypothesis 2: pi_M' vs pi_M on the near_obstacle states"
    assert [t.get_text() for t in ax.get_xticklabels()][:2] == [
        "obstacles\nqlearning\npaper",
        "obstacles\nqlearning\nexit_value",
    ]
    plt.close(fig)
