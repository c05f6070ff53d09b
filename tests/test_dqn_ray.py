"""DQN with real Ray collection workers (parallel=ray) and a real MLflow store."""

import pytest
import ray
import torch
from support import compose_config
from test_dqn import TINY

from pipeline.stages.train import run

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


RAY = [*TINY, "parallel=ray", "parallel.workers=2", "parallel.round_timeout_s=120"]


def test_two_ray_workers_feed_one_learner(tmp_path):
    metrics = run(compose_config(*RAY, f"out_dir={tmp_path}", "arena=open"))
    # 2 workers x 8 copies x 8 ticks = 128 frames per round, all kept
    assert metrics["train/steps"] == 2048 and metrics["train/replay_size"] == 2048
    assert metrics["train/grad_steps"] > 0 and metrics["eval/episodes"] == 16
    assert (tmp_path / "q_net.pt").is_file()


def test_the_network_is_logged_as_an_mlflow_model(tmp_path):
    import mlflow
    from mlflow.tracking import MlflowClient

    uri = f"sqlite:///{tmp_path}/mlflow.db"
    overrides = [o for o in TINY if o != "tracking=off"]
    cfg = compose_config(
        *overrides,
        "tracking=local",
        f"tracking.uri={uri}",
        "tracking.experiment=dqn-test",
        f"out_dir={tmp_path}/out",
        "arena=open",
    )
    run(cfg)
    client = MlflowClient(tracking_uri=uri)
    exp = client.get_experiment_by_name("dqn-test")
    (finished,) = client.search_runs([exp.experiment_id])
    assert finished.info.status == "FINISHED"
    artefacts = {f.path for f in client.list_artifacts(finished.info.run_id)}
    assert {"q_net.pt", "metrics.json", "trajectories.png"} <= artefacts
    mlflow.set_tracking_uri(uri)
    try:
        models = mlflow.search_logged_models(
            experiment_ids=[exp.experiment_id], output_format="list"
        )
        (model,) = [m for m in models if m.name == "q_net-out"]  # q_net-<out_dir name>
        assert model.source_run_id == finished.info.run_id
        net = mlflow.pytorch.load_model(model.model_uri)
    finally:
        mlflow.set_tracking_uri(None)  # it also set MLFLOW_TRACKING_URI for this process
    assert net(torch.zeros(2, 11)).shape == (2, 3)
