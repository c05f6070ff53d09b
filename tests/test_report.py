"""The report's tables and its refusal to write on a missing artefact; transfer checks."""

import math

import pytest
from support import compose_config

from pipeline.report.study import agreement_rows
from pipeline.report.tables import fmt, markdown_table, transfer_table
from pipeline.stages import report


def test_cells_show_three_decimals_counts_as_integers_and_nan_as_na():
    assert [fmt(0.98765), fmt(1000000.0), fmt(1.0), fmt(math.nan), fmt("wall_hole")] == [
        "0.988",
        "1,000,000",
        "1.000",
        "n/a",
        "wall_hole",
    ]


def test_markdown_table_uses_labels_for_headers_and_keeps_row_order():
    rows = [{"a": "x", "b": 0.5}, {"a": "y", "b": 0.25}]
    assert markdown_table(rows, ["a", "b"], {"b": "rate"}).splitlines() == [
        "| a | rate |",
        "|---|---|",
        "| x | 0.500 |",
        "| y | 0.250 |",
    ]


def test_transfer_table_orders_rows_and_columns_as_the_study_then_extra_arenas():
    matrix = {
        "qlearning": {
            "b": {"open": 1.0, "a": 0.1, "b": 0.9},
            "a": {"open": 0.5, "a": 1.0, "b": 0.0},
        }
    }
    lines = transfer_table(matrix, ["a", "b"]).splitlines()
    assert lines[0] == "**qlearning**"
    assert lines[2:] == [
        "| trained in | a | b | open |",
        "|---|---|---|---|",
        "| a | 1.000 | 0.000 | 0.500 |",
        "| b | 0.100 | 0.900 | 1.000 |",
    ]


def test_agreement_rows_pick_each_rules_figures_from_verify_json():
    verify = {
        ("obstacles", "qlearning", "near_obstacle"): {
            "skill/paper/agreement_visited": 0.7,
            "skill/exit_value/agreement_visited": 0.8,
            "skill/exact/exit_value/agreement_visited": 1.0,
            "skill/pi_m_success": 1.0,
        }
    }
    paper, exit_value = agreement_rows(verify, ["paper", "exit_value"])
    assert (paper["rule"], paper["agreement_visited"]) == ("paper", 0.7)
    assert math.isnan(paper["exact_agreement_visited"])  # not in verify.json: shown as n/a
    assert (exit_value["agreement_visited"], exit_value["exact_agreement_visited"]) == (0.8, 1.0)
    assert exit_value["case"] == "obstacles/qlearning/near_obstacle/exit_value"
    assert exit_value["pi_m_success"] == 1.0


def test_a_missing_artefact_names_the_stage_to_run_and_writes_nothing(tmp_path):
    cfg = compose_config(
        f"artifacts={tmp_path / 'artifacts'}",
        f"out_dir={tmp_path / 'reports'}",
        config_name="report",
    )
    with pytest.raises(FileNotFoundError, match="metrics.json not found: run the train stage"):
        report.run(cfg)
    assert not (tmp_path / "reports").exists()


def test_transfer_refuses_policies_of_different_robots():
    from pipeline.transfer.matrix import same_robot

    meta = {"robot": {"radius": 0.1}, "rf": {"k_min": 0.2}}
    other = {"robot": {"radius": 0.2}, "rf": {"k_min": 0.2}}
    same_robot({("qlearning", "a"): (None, meta), ("dqn", "a"): (None, dict(meta))})
    with pytest.raises(ValueError, match="dqn trained in b used another robot config"):
        same_robot({("qlearning", "a"): (None, meta), ("dqn", "b"): (None, other)})


def test_index_html_is_one_page_with_its_tables_and_figures_embedded(tmp_path):
    import base64

    from pipeline.report.tables import index_html

    png = b"\x89PNG\r\n\x1a\n fake"
    (tmp_path / "fig1.png").write_bytes(png)
    table = "| a | b |\n|---|---|\n| 1 | 2 |"
    text = f"# Study\n\n{table}\n\n![Fig. 1](fig1.png)\n\n![gone](missing.png)\n"
    page = index_html(text, tmp_path, "urf-study")
    assert page.startswith("<!DOCTYPE html>") and '<meta charset="utf-8">' in page
    assert "<h1>Study</h1>" in page and "<td>1</td>" in page
    assert f'src="data:image/png;base64,{base64.b64encode(png).decode()}"' in page
    assert 'src="missing.png"' in page  # a figure that is not there stays a link
