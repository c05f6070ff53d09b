"""The partial order over environments, from hand-made per-start successes, and the stage.

``success[trained_in][evaluated_in]`` lists one boolean array per seed: ``rates`` builds it
from success rates (the first ``round(rate * n)`` starts succeed, so two policies with the
same rate agree start by start and paired differences are exact).
"""

import json
import subprocess
import sys

import numpy as np
import pytest
from support import compose_config

from pipeline.transfer.order import OrderSettings, closure, hasse_edges, levels, partial_order

STARTS, SEEDS = 200, 3
SETTINGS = OrderSettings(margin=0.05, confidence=0.9, replicates=500, seed=0)


def rates(matrix: dict[str, dict[str, float | list[float]]]) -> dict:
    """Per-start successes from success rates (one rate, or one per seed)."""

    def runs(rate):
        per_seed = rate if isinstance(rate, list) else [rate] * SEEDS
        return [np.arange(STARTS) < round(r * STARTS) for r in per_seed]

    return {a: {b: runs(r) for b, r in row.items()} for a, row in matrix.items()}


CHAIN = rates(  # A's policy is as good as anyone's everywhere; B's as good as C's in C
    {
        "A": {"A": 1.0, "B": 1.0, "C": 1.0},
        "B": {"A": 0.2, "B": 1.0, "C": 1.0},
        "C": {"A": 0.1, "B": 0.3, "C": 1.0},
    }
)


def test_a_chain_gives_the_covering_edges_only():
    order = partial_order(CHAIN, SETTINGS)
    assert order.classes == [["A"], ["B"], ["C"]]
    assert [(order.classes[u], order.classes[v]) for u, v in order.hasse] == [
        (["A"], ["B"]),
        (["B"], ["C"]),
    ]  # A ⪰ C is measured too, but B lies between them: no A-C edge
    assert order.comparison("A", "C").at_least and order.verdict("A", "C") == "A ⪰ C"
    assert order.incomparable == [] and order.implied == []
    assert levels(3, order.hasse) == [0, 1, 2]


def test_a_pair_where_each_fails_in_the_others_arena_is_incomparable():
    order = partial_order(rates({"X": {"X": 1.0, "Y": 0.1}, "Y": {"X": 0.0, "Y": 0.95}}), SETTINGS)
    assert order.verdict("X", "Y") == "incomparable"
    assert order.incomparable == [("X", "Y")] and order.hasse == []
    assert order.classes == [["X"], ["Y"]]
    c = order.comparison("X", "Y")
    assert c.d == pytest.approx(0.1 - 0.95) and c.lo <= c.d <= c.hi and not c.at_least


def test_losses_within_the_margin_make_two_arenas_equivalent():
    # each policy fails in the other's arena on 3 % more starts than its own policy
    success = rates({"X": {"X": 1.0, "Y": 0.95}, "Y": {"X": 0.97, "Y": 0.98}})
    order = partial_order(success, SETTINGS)
    assert order.verdict("X", "Y") == "X ~ Y"
    assert order.classes == [["X", "Y"]] and order.hasse == [] and order.incomparable == []


def test_a_larger_margin_or_a_lower_confidence_orders_more_pairs():
    # one seed of Y's policy loses 10 % in X, the others 2 %: the CI over seeds is wide
    success = rates({"X": {"X": 1.0, "Y": 0.0}, "Y": {"X": [0.98, 0.98, 0.90], "Y": 1.0}})

    def y_over_x(**change):
        settings = OrderSettings(**{**vars(SETTINGS), **change})
        return partial_order(success, settings).comparison("Y", "X")

    base = y_over_x()
    assert not base.at_least and base.lo < -0.05
    assert y_over_x(margin=0.15).at_least  # a loss of 0.15 counts as no worse
    assert y_over_x(confidence=0.5).lo > base.lo  # a narrower CI: the lower bound rises
    assert y_over_x(confidence=0.99).lo <= base.lo
    assert not y_over_x(margin=0.0, confidence=0.5).at_least  # it does lose on average
    assert y_over_x(margin=0.0).d == pytest.approx(-(0.02 + 0.02 + 0.10) / 3)


def test_a_relation_that_is_not_transitive_is_closed_and_says_so():
    # A ⪰ B and B ⪰ C are measured, A ⪰ C is not (A's policy loses 8 % in C)
    success = rates(
        {
            "A": {"A": 1.0, "B": 0.97, "C": 0.92},
            "B": {"A": 0.0, "B": 1.0, "C": 0.97},
            "C": {"A": 0.0, "B": 0.0, "C": 1.0},
        }
    )
    order = partial_order(success, SETTINGS)
    assert not order.comparison("A", "C").at_least
    assert order.implied == [("A", "C")]
    assert [(order.classes[u][0], order.classes[v][0]) for u, v in order.hasse] == [
        ("A", "B"),
        ("B", "C"),
    ]


def test_closure_and_reduction_of_small_relations():
    r = np.array([[0, 1, 0], [0, 0, 1], [0, 0, 0]], bool)
    assert closure(r)[0, 2] and closure(r).diagonal().all() and not closure(r)[2, 0]
    above = np.array([[0, 1, 1], [0, 0, 1], [0, 0, 0]], bool)
    assert hasse_edges(above) == [(0, 1), (1, 2)]


def test_order_json_lists_every_pair_with_its_numbers():
    record = partial_order(CHAIN, SETTINGS).to_json()
    json.dumps(record)  # serialisable as it is
    assert len(record["comparisons"]) == 6 and len(record["pairs"]) == 3
    ab = record["pairs"][0]
    assert ab["verdict"] == "A ⪰ B"
    assert set(ab["A in B"]) == {"teacher", "arena", "d", "lo", "hi", "at_least"}
    assert record["hasse"] == [{"upper": ["A"], "lower": ["B"]}, {"upper": ["B"], "lower": ["C"]}]


@pytest.mark.parametrize(
    "change, message",
    [
        ({"margin": -0.1}, "order.margin must be in"),
        ({"confidence": 1.0}, "order.confidence must be in"),
        ({"replicates": 10}, "order.replicates must be >= 100"),
    ],
)
def test_settings_refuse_values_that_mean_nothing(change, message):
    with pytest.raises(ValueError, match=message):
        OrderSettings(**{**vars(SETTINGS), **change})


def test_successes_with_missing_cells_or_seeds_are_refused():
    with pytest.raises(ValueError, match="was not evaluated in"):
        partial_order({"X": {"X": [np.ones(5, bool)]}, "Y": {"Y": [np.ones(5, bool)]}}, SETTINGS)
    uneven = rates({"X": {"X": 1.0, "Y": 0.5}, "Y": {"X": 0.5, "Y": 1.0}})
    uneven["X"]["Y"] = uneven["X"]["Y"][:2]
    with pytest.raises(ValueError, match="seeds"):
        partial_order(uneven, SETTINGS)


TINY_AGENT = ["agent.total_steps=4000", "arena.copies=8", "agent.select_every_steps=2000"]
TINY_STUDY = ["study.arenas=[obstacles,corridor]", "study.agents=[qlearning]", "study.seeds=[0,1]"]


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    """Tiny Q-tables of two arenas x two seeds (train's own artefacts), then the transfer."""
    from pipeline.core.paths import train_dir
    from pipeline.stages import train, transfer

    root = tmp_path_factory.mktemp("artifacts")
    for arena in ("obstacles", "corridor"):
        for seed in (0, 1):
            out = train_dir(arena, "qlearning", seed, root)
            train.run(
                compose_config(
                    f"arena={arena}", f"seed={seed}", f"out_dir={out}", "tracking.enabled=false",
                    "agent.select_episodes=8", "eval.episodes=8", *TINY_AGENT,
                )
            )  # fmt: skip
    out = root / "transfer"
    cfg = compose_config(
        f"artifacts={root}", f"out_dir={out}", "tracking.enabled=false", "eval.episodes=8",
        "order.replicates=200", *TINY_STUDY, config_name="transfer",
    )  # fmt: skip
    return out, transfer.run(cfg)


def test_the_transfer_stage_writes_every_seeds_starts_and_the_order(tiny_study):
    from pipeline.core.io import load_npz

    out, matrix = tiny_study
    for name in ("transfer.json", "transfer_starts.npz", "order.json", "order.png"):
        assert (out / name).stat().st_size > 0, name
    meta, arrays = load_npz(out / "transfer_starts.npz")
    assert meta["axes"] == ["trained_in", "evaluated_in", "seed", "start"]
    assert meta["evaluated_in"] == ["obstacles", "corridor", "open"] and meta["seeds"] == [0, 1]
    success = arrays["success_qlearning"]
    assert success.shape == (2, 3, 2, 8) and success.dtype == bool
    # transfer.json keeps the rates of the tables' seed (0)
    assert matrix["qlearning"]["corridor"]["open"] == pytest.approx(success[1, 2, 0].mean())
    order = json.loads((out / "order.json").read_text())["qlearning"]
    assert order["arenas"] == ["obstacles", "corridor"] and order["seeds"] == 2
    assert order["margin"] == 0.05 and order["confidence"] == 0.9
    assert set(order["unordered_targets"]) == {"open"}  # evaluated there, but no own policy
    (pair,) = order["pairs"]
    c = pair["obstacles in corridor"]
    own = success[1, 1].astype(float)
    assert c["d"] == pytest.approx((success[0, 1].astype(float) - own).mean())
    assert c["lo"] <= c["d"] <= c["hi"] and c["at_least"] == (c["lo"] >= -0.05)


def test_bad_order_settings_are_refused_in_one_line_before_any_policy_is_read(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "pipeline.stages.transfer", "order.confidence=1.5",
         f"artifacts={tmp_path}/none", f"out_dir={tmp_path}/out", "tracking.enabled=false"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert done.returncode == 1
    assert done.stderr.strip().splitlines()[-1] == (
        "error: order.confidence must be in (0, 1), got 1.5"
    )
    assert not (tmp_path / "out").exists()


def test_the_figure_fits_the_report_page_and_labels_every_edge(tmp_path):
    from pipeline.core.io import save_figure
    from pipeline.transfer.order_report import order_figure

    order = partial_order(CHAIN, SETTINGS)
    fig = order_figure({"qlearning": order, "dqn": order})
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert "+0.00\n[+0.00, +0.00]" in texts and {"A", "B", "C"} <= set(texts)
    save_figure(tmp_path / "order.png", fig)
    width = int.from_bytes((tmp_path / "order.png").read_bytes()[16:20], "big")
    assert width <= 1400  # the report's page (tests/test_report_figures.py)


def wide_study() -> dict:
    """Eight arenas with long names: seven teach all that `open` does, nothing else is ordered."""
    names = ["obstacles", "wall_hole", "corridor", "open"]
    names += [f"sample-{f}-{k}" for k, f in enumerate(["obstacles", "wall_hole", "obstacles_wall"])]
    names += ["sample-corridor-2"]
    return rates(
        {a: {b: 1.0 if b in (a, "open") else 0.1 for b in names} for a in names}
    )  # fmt: skip


def test_a_wide_order_is_drawn_with_every_box_apart_and_fits_the_page(tmp_path):
    from matplotlib.text import Annotation

    from pipeline.core.io import save_figure
    from pipeline.transfer.order_report import order_figure

    order = partial_order(wide_study(), SETTINGS)
    assert len(order.hasse) == 7 and len(order.incomparable) == 21
    fig = order_figure({"qlearning": order, "dqn": order})
    assert fig.axes[0].get_gridspec().ncols == 1  # too wide side by side: stacked
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes[::2]:  # the diagrams; the notes' panels are between them
        boxes = [t.get_bbox_patch().get_window_extent(renderer) for t in ax.texts
                 if t.get_text() in order.arenas]  # fmt: skip
        assert len(boxes) == 8
        for i, b in enumerate(boxes):
            assert not any(b.overlaps(other) for other in boxes[i + 1 :]), ax.texts[i].get_text()
        arcs = [t for t in ax.texts if isinstance(t, Annotation) and t.arrowprops.get("ls")]
        assert arcs == []  # 21 incomparable pairs: listed under the panel, not drawn
    save_figure(tmp_path / "order.png", fig)
    width = int.from_bytes((tmp_path / "order.png").read_bytes()[16:20], "big")
    assert width <= 1400


def test_the_reports_table_reads_each_pair_in_plain_words():
    from pipeline.transfer.order_report import order_table

    near = rates({"X": {"X": 1.0, "Y": [0.99, 0.99, 0.87]}, "Y": {"X": 0.0, "Y": 1.0}})
    text = order_table(
        {
            "chain": partial_order(CHAIN, SETTINGS).to_json(),
            "near": partial_order(near, SETTINGS).to_json() | {"unordered_targets": {"open": ""}},
        }
    )
    assert "**chain** (3 seeds): order A ⪰ B; B ⪰ C" in text
    assert "A teaches what B teaches (pi_A as good in B, within 0.05), not the other way" in text
    # X's policy loses 0.05 in Y on average: not beyond the margin, but not surely within it
    assert "pi_X loses 0.05 in Y (within the margin on average, not surely)" in text
    assert "not ordered: open (no policy of their own)" in text
