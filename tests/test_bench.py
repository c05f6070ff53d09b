import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def bench(*args):
    return subprocess.run(
        [sys.executable, "-m", "pipeline.bench", *args], capture_output=True, text=True, timeout=300
    )


def test_sim_benchmark_prints_its_table():
    proc = bench("sim", "--ks", "1,4,32", "--seconds", "0.2")
    assert proc.returncode == 0, proc.stderr
    assert "| K | mode | robot-steps/s | x K=1 |" in proc.stdout
    assert "| PyBullet floor, robot-steps/s | x floor |" in proc.stdout
    assert "| 4 | qlearning |" in proc.stdout
    assert "| 32 | qlearning, no culling |" in proc.stdout
    assert "| 4 | qlearning, no culling |" not in proc.stdout  # too few copies to cull
    assert "culling speeds Q-learning at K=32 up " in proc.stdout
    rows = [line.split("|") for line in proc.stdout.splitlines() if line.startswith("| 32 |")]
    for row in rows:  # the PyBullet calls alone are a floor: no run is faster than it
        rate, floor = (float(row[i].replace(",", "")) for i in (3, 7))
        assert rate <= floor and abs(float(row[8].strip()[:-1]) - rate / floor) <= 0.01


def test_bench_refuses_an_unknown_arena_and_bad_numbers():
    proc = bench("sim", "--arena", "maze")
    assert proc.returncode == 2 and "unknown arena 'maze'; known:" in proc.stderr
    proc = bench("sim", "--ks", "1,zero")
    assert proc.returncode == 2 and "--ks must be comma-separated integers" in proc.stderr


def test_dqn_benchmark_prints_its_table():
    proc = bench("dqn", "--workers", "0", "--seconds", "0.3")
    assert proc.returncode == 0, proc.stderr
    assert "| W workers | collect frames/s | x in-process | train frames/s |" in proc.stdout
    assert "| in-process | " in proc.stdout and "grad steps/s" in proc.stdout
    proc = bench("dqn", "--workers", "0,-1")
    assert proc.returncode == 2 and "--workers must be comma-separated integers >= 0" in proc.stderr


def test_study_benchmark_counts_overlapping_runs_once_and_the_time_between_them():
    from pipeline.bench.study import Sample, gaps, mean_busy, table, union

    assert union([(4, 6), (0, 2), (1, 3)]) == [(0, 3), (4, 6)]
    assert gaps([(0, 3), (4, 6)], -1, 7) == [(-1, 0), (3, 4), (6, 7)]
    samples = [Sample(t, cores) for t, cores in [(1, 2.0), (2, 2.0), (4, 1.0), (5, 0.0)]]
    assert mean_busy(samples, [(0, 2)]) == 2.0 and mean_busy(samples, [(3, 5)]) == 0.5
    runs = [  # two retrain runs at once, then a report run
        {"stage": "retrain", "agent": "dqn", "start": 0.0, "end": 2.0},
        {"stage": "retrain", "agent": "dqn", "start": 0.5, "end": 2.0},
        {"stage": "report", "agent": "", "start": 3.0, "end": 4.0},
    ]
    rows = table(runs, samples, 0.0, 5.0).splitlines()
    assert rows[2] == "| retrain | dqn | 2 | 2 | 4 | 2.00 |"
    assert rows[3] == "| report | - | 1 | 1 | 1 | 1.00 |"
    assert rows[4] == "| outside runs | - | - | 2 | - | 0.00 |"  # 2-3 s and 4-5 s


def test_study_benchmark_refuses_a_directory_that_is_no_checkout(tmp_path):
    proc = bench("study", "--dir", str(tmp_path))
    assert proc.returncode == 1 and "has no dvc.yaml" in proc.stderr


def test_study_benchmark_without_dvc_on_path_says_what_to_activate():
    env = {**os.environ, "PATH": "/nonexistent"}
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.bench", "study", "--dir", str(REPO)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines()[-1].startswith("error: dvc is not on PATH: activate")


def test_scale_benchmark_prints_its_table_against_the_in_process_learner():
    proc = bench(
        "scale", "--workers", "1", "--seconds", "0.5", "--copies", "8", "--round-ticks", "10"
    )
    assert proc.returncode == 0, proc.stderr
    rows = [line for line in proc.stdout.splitlines() if line.startswith("| ")]
    assert rows[0] == "| W workers | robot-steps/s | x in-process | x W=1 |"
    assert rows[1].startswith("| in-process | ") and rows[1].endswith(" | 1.00x | – |")
    assert rows[2].startswith("| 1 | ") and rows[2].endswith(" | 1.00x |")


def test_vector_benchmark_prints_the_vector_envs_ratio_to_sync_and_async():
    proc = bench("vector", "--copies", "4", "--async-envs", "2", "--seconds", "0.3")
    assert proc.returncode == 0, proc.stderr
    header = "| variant | copies | robot-steps/s | vector env x | robot-steps per CPU s |"
    assert header in proc.stdout
    rows = {
        row[1].strip(): row
        for row in (line.split("|") for line in proc.stdout.splitlines())
        if len(row) == 8 and row[1].strip() in ("vector", "sync", "async")
    }
    assert [rows[m][2].strip() for m in ("vector", "sync", "async")] == ["4", "4", "2"]
    for rate, ratio in ((3, 4), (5, 6)):  # per wall second, per CPU second
        value = {m: float(row[rate].replace(",", "")) for m, row in rows.items()}
        for row in rows.values():  # the printed rates are rounded: a ratio to within 1 %
            expected = value["vector"] / float(row[rate].replace(",", ""))
            assert float(row[ratio].strip()[:-1]) == pytest.approx(expected, rel=0.01)
        assert min(value.values()) > 0
    assert "load average" in proc.stdout
    proc = bench("vector", "--copies", "0")
    assert proc.returncode == 2 and "--copies and --async-envs must be >= 1" in proc.stderr
