"""Upper bounds of a training job (pipeline/agents/limits.py): one line, before any work.

Budgets and sizes beyond what PyBullet, a local Ray or a week can take are refused before
the arena is built, Ray starts or an MLflow run exists.
"""

import os
import resource
import time

import pybullet
import pytest
from support import compose_config, run_module

from pipeline.agents.limits import MAX_STEPS, RAY_BATCH
from pipeline.schema import check_values

SMOKE = ["experiment=smoke"]
SENSORS_30 = "robot.sensor_angles=[" + ",".join(f"{i / 10}" for i in range(30)) + "]"


def refused_cli(tmp_path, *overrides):
    """The train stage's command line with ``overrides``: its error line, wall and CPU time.

    The CPU time is the stage process's own (user + system).
    """
    out = tmp_path / "out"
    t0, cpu0 = time.perf_counter(), children_cpu()
    proc = run_module(
        "pipeline.stages.train",
        *SMOKE,
        f"tracking.uri=sqlite:///{tmp_path / 'mlflow.db'}",
        f"out_dir={out}",
        *overrides,
        cwd=tmp_path,
    )
    elapsed, cpu = time.perf_counter() - t0, children_cpu() - cpu0
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr and "training obstacles/" not in proc.stderr
    assert not out.exists() and not (tmp_path / "mlflow.db").exists()  # no work, no MLflow run
    print(f"refused in {elapsed:.2f} s ({cpu:.2f} s CPU): {' '.join(overrides)}")
    return proc.stderr.strip().splitlines()[-1], elapsed, cpu


def children_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def contention():
    """How many times slower than alone a process runs now (the load over the cores)."""
    return max(1.0, os.getloadavg()[0] / (os.cpu_count() or 1))


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            ["agent.total_steps=1000000000000"],
            f"error: agent.total_steps must be <= {MAX_STEPS} (a week at 50,000 robot-steps/s",
        ),
        (
            ["agent=dqn", "agent.total_steps=1000000000000"],
            f"error: agent.total_steps must be <= {MAX_STEPS} (a week at 50,000 robot-steps/s",
        ),
        (
            ["arena.copies=100000"],
            "error: arena.copies must be <= 1820 with 9 sensors (robot.sensor_angles), got 100000",
        ),
        (
            ["parallel=ray", "parallel.workers=1000"],
            f"error: parallel.workers must be <= {os.cpu_count()} with a local Ray of "
            f"{os.cpu_count()} CPUs (os.cpu_count())",
        ),
    ],
)
def test_cli_refuses_what_the_machine_cannot_do_in_one_line_within_seconds(
    tmp_path, overrides, message
):
    line, elapsed, cpu = refused_cli(tmp_path, *overrides)
    assert line.startswith(message), line
    assert cpu < 10 and elapsed < 10 * contention(), (elapsed, cpu)


def test_refusals_of_the_value_checks_name_the_key_and_the_bound(tmp_path):
    def refused(*overrides):
        with pytest.raises(ValueError) as e:
            check_values(compose_config(f"out_dir={tmp_path}", *overrides))
        return str(e.value)

    assert refused("agent.total_steps=30240000001").startswith(
        "agent.total_steps must be <= 30240000000 (a week at 50,000 robot-steps/s, the fastest "
        "training measured, in one process), got 30240000001"
    )
    # two workers collect twice as fast: twice the budget
    check_values(
        compose_config(f"out_dir={tmp_path}", "parallel=ray", "agent.total_steps=60000000000")
    )
    assert refused("parallel=ray", "parallel.num_cpus=4", "parallel.workers=5").startswith(
        "parallel.workers must be <= 4 with a local Ray of 4 CPUs (parallel.num_cpus) at "
        "parallel.cpus_per_worker=1, got 5"
    )
    assert refused(SENSORS_30, "arena.copies=547").startswith(
        "arena.copies must be <= 546 with 30 sensors"
    )
    assert refused("arena.copies=1821").startswith("arena.copies must be <= 1820 with 9 sensors")
    assert refused("agent.select_every_steps=0", "agent.select_episodes=10000").startswith(
        "agent.select_episodes must be <= "
    )
    check_values(compose_config(f"out_dir={tmp_path}", "arena.copies=1820"))
    check_values(compose_config(f"out_dir={tmp_path}", "arena=open", "arena.copies=5000"))
    # a cluster's CPUs are Ray's to count
    check_values(
        compose_config(
            f"out_dir={tmp_path}",
            "parallel=ray",
            "parallel.workers=1000",
            "parallel.address=127.0.0.1:6379",
        )
    )


def test_pybullet_answers_at_most_ray_batch_rays_at_once():
    assert pybullet.MAX_RAY_INTERSECTION_BATCH_SIZE == RAY_BATCH + 1
    client = pybullet.connect(pybullet.DIRECT)

    def cast(n):
        return pybullet.rayTestBatch([[0, 0, 0]] * n, [[1, 0, 0]] * n, physicsClientId=client)

    try:
        assert len(cast(RAY_BATCH)) == RAY_BATCH
        assert len(cast(RAY_BATCH + 1)) == RAY_BATCH  # one reading lost
        with pytest.raises(pybullet.error, match="exceed the maximum batch size"):
            cast(RAY_BATCH + 2)
    finally:
        pybullet.disconnect(client)
