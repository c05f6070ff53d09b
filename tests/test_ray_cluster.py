"""A real two-node Ray cluster on this machine: workers spread over both nodes."""

import subprocess
import sys

import pytest
import ray
from ray.cluster_utils import Cluster
from support import config_group, run_forked

from pipeline.agents.tabular import QLearningConfig, TableSelector, learn
from pipeline.agents.tabular.ray_source import RaySource
from pipeline.arena.discretise import Discretiser
from pipeline.core.config import load_group

pytestmark = pytest.mark.slow

DISC = Discretiser((0.5, 1.0, 2.0, 3.0), 8, 0.3, 9)


@pytest.fixture(scope="module")
def cluster():
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    c.add_node(num_cpus=1)
    c.wait_for_nodes()
    ray.init(address=c.address, log_to_driver=False)
    yield c
    ray.shutdown()
    c.shutdown()


def test_workers_spread_across_both_nodes_and_learn(cluster):
    spec = {**load_group("arena", "open"), "copies": 8}
    parallel = {**config_group("parallel", "ray"), "round_ticks": 10}
    pool = RaySource(
        spec,
        load_group("robot", "default"),
        load_group("rf", "universal"),
        DISC,
        seed=0,
        parallel=parallel,
    )
    try:
        assert len(set(pool.node_ids())) == 2
        agent = QLearningConfig.from_dict(
            {**load_group("agent", "qlearning"), "total_steps": 8000, "select_episodes": 0}
        )
        result = learn(pool, DISC, 3, agent, TableSelector(None, DISC, []), 10)
    finally:
        pool.close()
    assert result.steps == 8000
    assert (result.q != 0).any()


def test_train_stage_joins_an_existing_cluster_by_address(cluster, tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pipeline.stages.train",
            "arena=open",
            "parallel=ray",
            f"parallel.address={cluster.address}",
            "agent.total_steps=4000",
            "arena.copies=8",
            "eval.episodes=8",
            "agent.select_episodes=0",
            f"out_dir={out}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "2 Ray arena workers" in proc.stdout  # Hydra logs to stdout
    assert (out / "metrics.json").is_file()


def test_an_unreachable_cluster_is_refused_quickly(tmp_path):
    proc = run_forked(  # python -m pipeline.stages.train, in a fork (see support.run_forked)
        "pipeline.stages.train",
        "parallel=ray",
        "parallel.address=127.0.0.1:1",
        f"out_dir={tmp_path}/x",
        cwd=tmp_path,
        timeout=60,
    )
    assert proc.returncode != 0
    assert "no Ray cluster answers at parallel.address='127.0.0.1:1'" in proc.stderr
    assert not (tmp_path / "x" / "metrics.json").exists()
