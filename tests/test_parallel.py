"""Ray arena workers on a real local Ray (2 CPUs), with a worker killed mid-run."""

import logging
import threading
import time

import numpy as np
import pytest
import ray
from support import config_group

from pipeline.agents.tabular import QLearningConfig, TableSelector, greedy_policy, learn
from pipeline.agents.tabular.ray_source import RaySource
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.evaluate import evaluate
from pipeline.core.config import load_group

pytestmark = pytest.mark.slow

DISC = Discretiser((0.5, 1.0, 2.0, 3.0), 8, 0.3, 9)
PARALLEL = {**config_group("parallel", "ray"), "round_ticks": 10, "round_timeout_s": 60}


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def agent(**changes):
    return QLearningConfig.from_dict(
        {**load_group("agent", "qlearning"), "select_episodes": 0, **changes}
    )


def pool_for(arena, copies, **parallel):
    spec = {**load_group("arena", arena), "copies": copies}
    return RaySource(
        spec,
        load_group("robot", "default"),
        load_group("rf", "universal"),
        DISC,
        seed=0,
        parallel={**PARALLEL, **parallel},
    )


def test_two_workers_learn_the_open_arena():
    pool = pool_for("open", 16)
    batch = make_arena_batch("open", copies=16)
    try:
        result = learn(pool, DISC, 3, agent(total_steps=60000), TableSelector(batch, DISC, []), 10)
        starts = batch.sample_starts(np.random.default_rng(1), 64)
        ev = evaluate(batch, greedy_policy(result.q, DISC), starts)
    finally:
        pool.close()
        batch.close()
    assert result.steps == 60000  # 1875 ticks of 2 workers x 16 copies
    assert ev.success.mean() >= 0.9


def test_a_killed_worker_is_restarted_and_the_budget_is_kept(caplog):
    pool = pool_for("obstacles", 8, round_ticks=20)
    victim = pool.actors[1]
    ray.get(victim.node_id.remote())  # up and running

    def kill_soon():
        time.sleep(1.0)
        ray.kill(victim, no_restart=False)

    killer = threading.Thread(target=kill_soon)
    killer.start()
    try:
        with caplog.at_level(logging.WARNING, logger="pipeline.core.parallel"):
            result = learn(
                pool, DISC, 3, agent(total_steps=48000), TableSelector(None, DISC, []), 20
            )
    finally:
        killer.join()
        pool.close()
    assert result.steps == 48000
    assert pool.restarts >= 1
    assert "worker 1 died; Ray restarts it" in caplog.text


def test_a_worker_that_cannot_restart_fails_the_job_clearly():
    pool = pool_for("open", 4, max_restarts=0)
    ray.kill(pool.actors[0], no_restart=True)
    try:
        with pytest.raises(RuntimeError, match="worker 0 died and could not be recovered"):
            learn(pool, DISC, 3, agent(total_steps=4000), TableSelector(None, DISC, []), 10)
    finally:
        pool.close()
