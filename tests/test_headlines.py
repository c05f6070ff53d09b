"""Each stage run's MLflow description: one line of what it found."""

from pipeline.report.headlines import headline
from pipeline.tracking.logger import _finite


def test_a_train_run_reads_as_its_success_and_episode_length():
    m = {"eval/success_rate": 0.97, "eval/mean_steps": 108.46, "eval/episodes": 200.0}
    assert headline("train", m) == "success 0.970 in 108.5 steps (200 greedy episodes)"


def test_a_verify_run_lists_each_rule_it_measured():
    m = {"skill/paper/a1": 0.9481, "skill/paper/d_success": -0.012, "skill/floor/a1": 0.93}
    assert headline("verify", m) == "paper: a1 0.948, d_success -0.012"


def test_the_report_reads_as_the_verdicts():
    summary = {
        "h2/dqn/paper/verdict": "pass",
        "h2/qlearning/exit_value/verdict": "fail",
        "h2/qlearning/exit_value/wall_hole/a1": 0.9,
        "h1/obstacles/qlearning/success_rate": 1.0,
    }
    assert headline("report", summary) == "H2: dqn/paper PASS, qlearning/exit_value FAIL"


def test_no_headline_for_metrics_a_stage_lacks_or_an_unknown_stage():
    assert headline("train", {"eval/success_rate": 1.0}) is None
    assert headline("bench", {"x": 1.0}) is None


def test_metrics_are_logged_to_12_significant_digits():
    assert _finite(0.020128000000000007) == 0.020128
    assert _finite(float("nan")) is None and _finite("text") is None
