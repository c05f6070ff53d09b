"""Upper bounds of a training job (pipeline/agents/limits.py): one line, before any work.

Budgets and sizes beyond what PyBullet, a local Ray, a week or the memory of the machine
can take are refused before the arena is built, Ray starts or an MLflow run exists.
"""

import os
import resource
import time

import pybullet
import pytest
from support import compose_config, run_module

from pipeline.agents import limits
from pipeline.agents.limits import MAX_STEPS, RAY_BATCH, check_memory, train_needs
from pipeline.agents.registry import schemas
from pipeline.runtime.lifecycle import run_or_exit
from pipeline.runtime.schema import check_values
from pipeline.stages.train import run

SMOKE = ["experiment=smoke"]
GB = 10**9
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
        (
            ["arena.copies=1", "agent.total_steps=20000000000"],
            "error: agent.total_steps must be <= ",  # the learner's list of rounds: 2 TB
        ),
    ],
)
def test_cli_refuses_what_the_machine_cannot_do_in_one_line_within_seconds(
    tmp_path, overrides, message
):
    line, elapsed, cpu = refused_cli(tmp_path, *overrides)
    assert line.startswith(message), line
    assert cpu < 10 and elapsed < 10 * contention(), (elapsed, cpu)


@pytest.fixture
def memory(monkeypatch):
    """This machine with ``available`` bytes of memory free (8 GB unless set)."""

    class Memory:
        available = 8 * GB

    monkeypatch.setattr(limits, "available_memory", lambda: Memory.available)
    return Memory


def needs(*overrides):
    cfg = compose_config(*overrides)
    return train_needs(cfg, schemas()[str(cfg.agent.name)].from_dict(cfg.agent))


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (  # the tabular learner's list of rounds and learning curve
            ["arena.copies=1", "agent.total_steps=20000000000"],
            "agent.total_steps must be <= ",
        ),
        (["agent.log_every_steps=0", "agent.total_steps=2000000000"], "agent.total_steps must be"),
        ([SENSORS_30], "robot.sensor_angles=30 sensors: the Q-table (42949672960 states"),
        (["agent=dqn", "agent.buffer.size=1000000000"], "agent.buffer.size must be <= "),
        (
            ["agent=dqn", "agent.network.hidden=[100000,100000]"],
            "agent.network.hidden=[100000, 100000]: the networks (10001600003 parameters",
        ),
        (["agent=dqn", "agent.collector.ticks_per_batch=10000000"], "agent.collector.ticks_per"),
        (["agent=dqn", "agent.buffer.batch_size=10000000"], "agent.buffer.batch_size must be <="),
        (  # 100 Ray workers' processes: the CPUs are there, their memory is not
            ["parallel=ray", "parallel.workers=100", "parallel.num_cpus=100"],
            "parallel.workers must be <= ",
        ),
        (["eval.episodes=200000000", "rf.max_steps=1"], "eval.episodes must be <= "),
    ],
)
def test_memory_beyond_the_available_is_refused_in_one_line_before_any_work(
    memory, tmp_path, overrides, message
):
    cfg = compose_config(*SMOKE, "tracking=off", f"out_dir={tmp_path}/out", *overrides)
    t0 = time.perf_counter()
    with pytest.raises(SystemExit) as ended:
        run_or_exit(run, cfg)
    elapsed = time.perf_counter() - t0
    line = str(ended.value)
    assert line.startswith(f"error: {message}"), line
    assert "\n" not in line and "of memory are available" in line
    assert "8.0 GB of memory are available" in line
    assert not (tmp_path / "out").exists()
    assert elapsed < 10, elapsed


@pytest.mark.parametrize(
    "overrides",
    [
        ["arena.copies=1", "agent.total_steps=20000000000"],
        ["agent=dqn", "agent.buffer.size=1000000000"],
        ["parallel=ray", "parallel.workers=100", "parallel.num_cpus=100"],
        ["agent=dqn", "parallel=ray", "parallel.workers=50", "parallel.num_cpus=50"],
    ],
)
def test_the_bound_named_is_the_largest_value_that_fits(memory, overrides):
    with pytest.raises(ValueError) as refused:
        check_memory(needs(*overrides), memory.available)
    key, _, rest = str(refused.value).partition(" must be <= ")
    bound = int(rest.split()[0])
    check_memory(needs(*overrides, f"{key}={bound}"), memory.available)
    above = bound + 1 + bound // 10**6  # within rounding: a curve point per log_every_steps
    with pytest.raises(ValueError, match=f"{key} must be <= "):
        check_memory(needs(*overrides, f"{key}={above}"), memory.available)


@pytest.mark.parametrize(
    ("overrides", "most"),
    [([], 1), (["agent=dqn"], 1.5), (["parallel=ray"], 2), (["agent=dqn", "parallel=ray"], 3)],
)
def test_the_study_s_configs_need_a_few_gigabytes_at_most(overrides, most):
    found = sum(n.nbytes for n in needs(*overrides))
    assert 0.3 * GB < found < most * GB
    check_memory(needs(*overrides))  # and this machine has them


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


def test_warmup_beyond_the_replay_buffer_is_refused():
    with pytest.raises(ValueError, match=r"agent.buffer.warmup_frames must be <= agent.buffer"):
        needs("agent=dqn", "agent.buffer.size=1000", "agent.buffer.warmup_frames=1001")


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
