import subprocess
import sys


def bench(*args):
    return subprocess.run(
        [sys.executable, "-m", "pipeline.bench", *args], capture_output=True, text=True, timeout=300
    )


def test_sim_benchmark_prints_its_table():
    proc = bench("sim", "--ks", "1,4,32", "--seconds", "0.2")
    assert proc.returncode == 0, proc.stderr
    assert "| K | mode | robot-steps/s | x K=1 |" in proc.stdout
    assert "| 4 | qlearning |" in proc.stdout
    assert "| 32 | qlearning, no culling |" in proc.stdout
    assert "| 4 | qlearning, no culling |" not in proc.stdout  # too few copies to cull
    assert "culling speeds Q-learning at K=32 up " in proc.stdout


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
