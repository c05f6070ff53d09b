"""pipeline.tracking against real MLflow: a temporary SQLite store and a real server."""

import json
import os
import re
import shutil
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from omegaconf import OmegaConf
from support import compose_config, free_port, mlflow_servers, run_forked

from pipeline.core.config import load_group
from pipeline.tracking import (
    CONFIG_ARTIFACT,
    MAX_PARAM_VAL_LENGTH,
    TRUNCATED,
    TrackingError,
    check_tracking,
    flatten_config,
    tracked_run,
)

REPO = Path(__file__).resolve().parents[1]
HISTORY_KEYS = (
    "train/return",
    "train/success_rate",
    "train/greedy_success_rate",
    "train/episodes",
    "train/epsilon",
    "train/alpha",  # the DQN logs train/lr
    "perf/steps_per_s",
)
N_POINTS = 200
OUTPUTS = (
    "q_table.npz",
    "metrics.json",
    "learning_curve.csv",
    "arena.png",
    "trajectories.png",
    "learning_curve.png",
    ".hydra/config.yaml",
)


def client(uri):
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=uri)


def project_config(*overrides):
    return compose_config(*overrides)


def local(uri, experiment, **extra):
    """The ``local`` tracking group, resolved, pointed at ``uri``."""
    node = OmegaConf.create(load_group("tracking", "local"))
    return {**OmegaConf.to_container(node, resolve=True), "uri": uri, "experiment": experiment}


def subprocess_env():
    return {**os.environ, "PYTHONPATH": str(REPO)}


@pytest.fixture(scope="module")
def template_db(tmp_path_factory):
    """An empty MLflow database with its tables (creating them takes seconds): copy it."""
    path = tmp_path_factory.mktemp("template") / "mlflow.db"
    client(f"sqlite:///{path}")
    return path


@pytest.fixture(scope="module")
def store(template_db, tmp_path_factory):
    """One SQLite store for the in-process tests."""
    path = tmp_path_factory.mktemp("store") / "mlflow.db"
    shutil.copy(template_db, path)
    return f"sqlite:///{path}"


@pytest.fixture
def tracking(store, request):
    return local(store, re.sub(r"\W+", "-", request.node.name))


@pytest.fixture
def out_dir(tmp_path):
    """What the train stage writes, with a learning curve of N_POINTS rows."""
    out = tmp_path / "out"
    (out / ".hydra").mkdir(parents=True)
    rows = ["step," + ",".join(HISTORY_KEYS)]
    for i in range(1, N_POINTS + 1):
        greedy = "nan" if i < 5 else f"{i / N_POINTS}"  # before the first policy selection
        rows.append(f"{i * 1000},{-1 + i / 100},{i / N_POINTS},{greedy},{i},0.1,0.2,{5000 + i}")
    (out / "learning_curve.csv").write_text("\n".join(rows) + "\n")
    metrics = {"eval/success_rate": 0.75, "eval/mean_steps": 41.5, "train/steps": 200000.0}
    (out / "metrics.json").write_text(json.dumps({**metrics, "perf/steps_per_s": 4321.0}))
    for name in ("q_table.npz", "arena.png", "trajectories.png", "learning_curve.png"):
        (out / name).write_bytes(os.urandom(256))
    (out / ".hydra/config.yaml").write_text("seed: 0\n")
    return out


def test_config_group_files():
    on = OmegaConf.to_container(OmegaConf.create(load_group("tracking", "local")), resolve=True)
    off = OmegaConf.to_container(OmegaConf.create(load_group("tracking", "off")), resolve=True)
    assert on == {
        "enabled": True,
        "uri": "sqlite:///mlflow.db",
        "experiment": "urf-study",
        "sweep_id": None,
    }
    assert off["enabled"] is False and off.keys() == on.keys()
    study = OmegaConf.create({"study": {"name": "s1"}, "tracking": load_group("tracking", "local")})
    assert study.tracking.experiment == "s1"


def test_flatten_config_dotted_keys_lists_and_truncation():
    cfg = project_config("arena=obstacles")
    params = flatten_config(cfg)
    assert params["arena.name"] == "obstacles"
    assert params["agent.alpha_start"] == "0.2"
    assert params["arena.start.x"] == "[0.4, 3.6]"
    assert json.loads(params["arena.cylinders"])[0] == {"centre": [0.9, 1.5], "radius": 0.25}
    assert params["arena.walls"] == "[]" and params["seed"] == "0"
    assert "eval.episodes" in params
    long = flatten_config({"a": {"b": list(range(5000))}, "tracking": {"uri": "x"}})
    assert len(long["a.b"]) == MAX_PARAM_VAL_LENGTH and long["a.b"].endswith(TRUNCATED)
    assert list(long) == ["a.b"]


def test_run_logs_params_tags_history_metrics_and_artifacts(tracking, out_dir):
    cfg = project_config("arena=corridor", "seed=3", f"out_dir={out_dir}")
    with tracked_run(tracking, cfg, tags={"study": "t"}) as tracker:
        tracker.log_outputs(out_dir)
    c = client(tracking["uri"])
    run = c.get_run(tracker.run_id)
    assert run.info.status == "FINISHED"
    assert run.info.run_name == "corridor-qlearning-seed3"
    exp = c.get_experiment(run.info.experiment_id)
    assert exp.name == tracking["experiment"]
    p, tags = run.data.params, run.data.tags
    assert p["arena.name"] == "corridor" and p["agent.alpha_start"] == "0.2"
    assert p["arena.cylinders"] == "[]" and json.loads(p["arena.walls"])[0]["thickness"] == 0.1
    assert not [k for k in p if k.startswith("tracking")]
    assert (tags["arena"], tags["agent"], tags["seed"], tags["study"]) == (
        "corridor",
        "qlearning",
        "3",
        "t",
    )
    assert tags["out_dir"] == str(out_dir)
    assert "sweep_id" not in tags and "mlflow.parentRunId" not in tags
    commit = tags["git_commit"]
    assert re.fullmatch(r"[0-9a-f]{40}", commit)
    kind = subprocess.run(["git", "cat-file", "-t", commit], cwd=REPO, capture_output=True)
    assert kind.stdout.strip() == b"commit"
    # metric histories, with their steps; NaN points are left out
    ret = c.get_metric_history(tracker.run_id, "train/return")
    assert sorted(m.step for m in ret) == [i * 1000 for i in range(1, N_POINTS + 1)]
    assert {m.step: m.value for m in ret}[2000] == pytest.approx(-0.98)
    greedy = c.get_metric_history(tracker.run_id, "train/greedy_success_rate")
    assert min(m.step for m in greedy) == 5000 and len(greedy) == N_POINTS - 4
    for key in HISTORY_KEYS:
        assert key in run.data.metrics
    # final metrics at the last step; the overall steps/s is the latest value
    final = c.get_metric_history(tracker.run_id, "eval/success_rate")
    assert [(m.step, m.value) for m in final] == [(N_POINTS * 1000, 0.75)]
    assert run.data.metrics["perf/steps_per_s"] == 4321.0
    # every output file, the .hydra folder included, and the resolved config
    local_dir = Path(c.download_artifacts(tracker.run_id, "", str(out_dir.parent / "dl")))
    for name in OUTPUTS:
        assert (local_dir / name).read_bytes() == (out_dir / name).read_bytes(), name
    resolved = OmegaConf.load(local_dir / CONFIG_ARTIFACT)
    assert resolved.out_dir == str(out_dir) and resolved.arena.name == "corridor"
    assert "mlruns" in run.info.artifact_uri  # beside the database


def test_failing_job_ends_failed_and_reraises(tracking):
    with pytest.raises(RuntimeError, match="boom"), tracked_run(tracking, {"seed": 1}) as tracker:
        tracker.log_metrics({"train/return": 1.0}, step=10)
        raise RuntimeError("boom")
    run = client(tracking["uri"]).get_run(tracker.run_id)
    assert run.info.status == "FAILED"
    assert run.data.tags["error"] == "RuntimeError: boom"
    assert run.data.metrics == {"train/return": 1.0}


TRACKED_JOB = """
import sys
from pipeline.tracking import tracked_run
tracking = {"enabled": True, "uri": sys.argv[1], "experiment": "job", "sweep_id": None}
with tracked_run(tracking, {"seed": 0}) as tracker:
    tracker.log_metrics({"eval/success_rate": 0.5}, step=3)
    assert "mlflow" not in sys.modules, "the job imported mlflow"
    if sys.argv[2] == "hang":
        print(tracker.run_id, flush=True)
        sys.stdin.read()  # until killed
assert "mlflow" not in sys.modules, "the job imported mlflow"
print(tracker.run_id)
"""


def tracked_job(tmp_path, mode):
    """A job process running :data:`TRACKED_JOB` (``mode``: "end" or "hang"); its store."""
    uri = f"sqlite:///{tmp_path / 'm.db'}"
    job = subprocess.Popen(
        [sys.executable, "-c", TRACKED_JOB, uri, mode],
        cwd=tmp_path,
        env=subprocess_env(),
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    return job, uri


def test_the_job_never_imports_mlflow_its_tracker_process_logs_the_run(tmp_path):
    job, uri = tracked_job(tmp_path, "end")
    out, err = job.communicate(timeout=120)
    assert job.returncode == 0, err[-3000:]
    run = client(uri).get_run(out.strip())
    assert run.info.status == "FINISHED" and run.data.metrics == {"eval/success_rate": 0.5}


def test_a_job_killed_by_sigkill_has_its_run_ended_killed_by_its_tracker(tmp_path):
    job, uri = tracked_job(tmp_path, "hang")
    run_id = job.stdout.readline().strip()  # the run exists
    job.kill()
    job.communicate(timeout=120)  # the tracker shares the job's stderr: it has exited too
    run = client(uri).get_run(run_id)
    assert run.info.status == "KILLED"
    assert "ended by its tracker" in run.data.tags["error"]
    assert run.data.metrics == {"eval/success_rate": 0.5}  # what was sent before still counts


@pytest.mark.parametrize(
    ("args", "prestarts"),
    [
        (["arena=corridor", "seed=1"], True),
        (["tracking=local"], True),
        (["tracking=off"], False),
        (["tracking.enabled=false"], False),
        (["tracking.enabled=False", "seed=1"], False),
        (["-m", "seed=0,1"], False),  # a multirun's jobs may run in Ray tasks
        (["--multirun", "seed=0,1"], False),
    ],
)
def test_a_stage_starts_its_tracker_first_thing_unless_it_cannot_track(args, prestarts):
    from pipeline.runtime.lifecycle import may_track

    assert may_track(args) is prestarts


def test_a_stage_that_stops_before_its_run_leaves_its_spare_tracker_unused(tmp_path):
    db = tmp_path / "m.db"
    done = run_forked(  # python -m pipeline.stages.train, in a fork (see support.run_forked)
        "pipeline.stages.train",
        "arena=no_such_arena",
        f"tracking.uri=sqlite:///{db}",
        f"out_dir={tmp_path / 'out'}",
        cwd=tmp_path,
        env=subprocess_env(),
        timeout=120,  # the spare tracker shares the stage's stderr: it has ended too
    )
    assert done.returncode == 1 and "Could not find 'arena/no_such_arena'" in done.stderr
    assert not db.exists()  # it opened no store


def test_a_call_mlflow_refuses_fails_the_job_with_one_line_and_the_run(tracking):
    with (
        pytest.raises(TrackingError, match=r"^tracking: MLflow run at .* is incomplete: ") as e,
        tracked_run(tracking, {"seed": 0}) as tracker,
    ):
        tracker.log_metrics({"bad*key": 1.0})  # MLflow refuses the name
        tracker.set_tags({"after": "the failure"})  # not made
    assert "\n" not in str(e.value) and "bad*key" in str(e.value)
    run = client(tracking["uri"]).get_run(tracker.run_id)
    assert run.info.status == "FAILED"
    assert run.data.tags["error"].startswith("tracking: MlflowException")
    assert "after" not in run.data.tags


def test_a_tracking_failure_does_not_hide_the_jobs_own_exception(tracking):
    with pytest.raises(RuntimeError, match="boom"), tracked_run(tracking, {"seed": 0}) as tracker:
        tracker.log_metrics({"bad*key": 1.0})
        raise RuntimeError("boom")
    run = client(tracking["uri"]).get_run(tracker.run_id)
    assert run.info.status == "FAILED" and run.data.tags["error"] == "RuntimeError: boom"


def test_a_tracker_that_dies_fails_the_job_with_one_line(tracking):
    with (
        pytest.raises(TrackingError, match="tracker process ended unexpectedly") as e,
        tracked_run(tracking, {"seed": 0}) as tracker,
    ):
        tracker.run_id  # noqa: B018  (the run exists)
        tracker._tracker._proc.kill()
    assert "\n" not in str(e.value)


def test_a_deleted_experiment_is_refused_before_the_job_runs_naming_the_fix(tracking):
    with tracked_run(tracking, {"seed": 0}) as tracker:
        pass
    c = client(tracking["uri"])
    exp_id = c.get_run(tracker.run_id).info.experiment_id
    c.delete_experiment(exp_id)
    ran = False
    with (
        pytest.raises(ValueError, match=f"is deleted: restore it .*--experiment-id {exp_id}"),
        tracked_run(tracking, {"seed": 0}),
    ):
        ran = True
    assert not ran


def test_runs_a_killed_process_left_running_are_ended_by_the_next_run_into_its_out_dir(
    tracking, tmp_path
):
    out = str(tmp_path / "run")
    with tracked_run(tracking, {"seed": 0}):  # the experiment exists
        pass
    c = client(tracking["uri"])
    exp_id = c.get_experiment_by_name(tracking["experiment"]).experiment_id
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True
    )
    here = socket.gethostname()

    def left_running(host, pid, into=out):  # what a process killed by SIGKILL leaves
        tags = {"out_dir": into, "host": host, "pid": str(pid)}
        return c.create_run(exp_id, tags=tags).info.run_id

    stale = left_running(here, int(dead.stdout))
    alive = left_running(here, os.getpid())  # still running: leave it
    elsewhere = left_running("another-host", int(dead.stdout))  # cannot tell: leave it
    other_dir = left_running(here, int(dead.stdout), into=str(tmp_path / "other"))
    with tracked_run(tracking, {"seed": 0, "out_dir": out}) as tracker:
        pass
    status = {
        run_id: c.get_run(run_id).info.status for run_id in (stale, alive, elsewhere, other_dir)
    }
    assert status == {stale: "KILLED", alive: "RUNNING", elsewhere: "RUNNING", other_dir: "RUNNING"}
    assert "ended by a later run" in c.get_run(stale).data.tags["error"]
    mine = c.get_run(tracker.run_id).data.tags
    assert (mine["host"], mine["pid"], mine["out_dir"]) == (here, str(os.getpid()), out)


def test_log_pytorch_model_logs_the_callers_network(tracking, tmp_path):
    """Only the model the caller logs: ``log_outputs`` logs none, even beside a ``q_net.pt``."""
    import mlflow
    import numpy as np
    import torch

    torch.manual_seed(0)
    net = torch.nn.Linear(3, 2)
    (tmp_path / "q_net.pt").write_bytes(b"not a network")
    before = os.environ.get("MLFLOW_TRACKING_URI")
    with tracked_run(tracking, {"seed": 0}) as tracker:
        tracker.log_outputs(tmp_path)
        tracker.log_pytorch_model(net, "tiny", np.zeros((2, 3), dtype=np.float32))
    assert os.environ.get("MLFLOW_TRACKING_URI") == before  # the fluent API's URI is undone
    run = client(tracking["uri"]).get_run(tracker.run_id)
    assert run.info.status == "FINISHED"
    mlflow.set_tracking_uri(tracking["uri"])
    try:
        models = mlflow.search_logged_models(
            experiment_ids=[run.info.experiment_id], output_format="list"
        )
        (model,) = models
        assert model.name == "tiny" and model.source_run_id == tracker.run_id
        loaded = mlflow.pytorch.load_model(model.model_uri)
    finally:
        mlflow.set_tracking_uri(None)  # it also set MLFLOW_TRACKING_URI for this process
    x = torch.rand(4, 3)
    assert torch.equal(loaded(x), net(x))


def parents(c, exp_id, sweep_id):
    return c.search_runs(
        [exp_id], filter_string=f"tags.sweep_id = '{sweep_id}' and tags.is_parent = 'true'"
    )


def test_runs_of_a_sweep_share_one_parent(tracking):
    tracking = {**tracking, "sweep_id": "sweep-a"}
    ids = []
    for seed in (0, 1):
        with tracked_run(tracking, {"seed": seed, "agent": {"name": "qlearning"}}) as tracker:
            tracker.log_metrics({"eval/success_rate": 0.5 + seed / 4})
        ids.append(tracker.run_id)
    c = client(tracking["uri"])
    runs = [c.get_run(i) for i in ids]
    (parent,) = parents(c, runs[0].info.experiment_id, "sweep-a")
    assert parent.data.tags["mlflow.runName"] == "sweep sweep-a"
    assert parent.info.status == "FINISHED"
    for run in runs:
        assert run.data.tags["mlflow.parentRunId"] == parent.info.run_id
        assert run.data.tags["sweep_id"] == "sweep-a" and "is_parent" not in run.data.tags
    assert parent.info.end_time >= runs[1].info.end_time


def test_racing_jobs_settle_on_the_oldest_parent(tracking):
    """A job whose own new parent turns out not to be the oldest re-points and deletes it."""
    tracking = {**tracking, "sweep_id": "sweep-race"}
    c = client(tracking["uri"])
    with tracked_run(tracking, {"seed": 0}) as tracker:
        run = c.get_run(tracker.run_id)
        own = run.data.tags["mlflow.parentRunId"]
        # a racing job created its parent earlier but committed it after our search
        older = c.create_run(
            run.info.experiment_id,
            start_time=run.info.start_time - 1000,
            tags={"sweep_id": "sweep-race", "is_parent": "true"},
        ).info.run_id
    run = c.get_run(tracker.run_id)
    assert run.data.tags["mlflow.parentRunId"] == older
    assert c.get_run(own).info.lifecycle_stage == "deleted"
    assert [r.info.run_id for r in parents(c, run.info.experiment_id, "sweep-race")] == [older]


APP = """
import hydra
from pipeline.tracking import tracked_run

@hydra.main(version_base="1.3", config_path=None, config_name=None)
def main(cfg):
    with tracked_run(cfg.tracking, cfg) as tracker:
        tracker.log_metrics({"eval/success_rate": float(cfg.seed)})

main()
"""


def test_hydra_multirun_jobs_in_separate_processes_share_one_parent(tmp_path):
    """Two processes, one sweep dir (as Ray tasks of one sweep), a new database."""
    (tmp_path / "app.py").write_text(textwrap.dedent(APP))
    uri = f"sqlite:///{tmp_path / 'new.db'}"
    sweep_dir = tmp_path / "multirun" / "2030-01-01_00-00-00"
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "app.py",
                "-m",
                f"+seed={seed}",
                "+tracking.enabled=true",
                f"+tracking.uri={uri}",
                "+tracking.experiment=sweeps",
                "+tracking.sweep_id=null",
                f"hydra.sweep.dir={sweep_dir}",
                "hydra.sweep.subdir=${seed}",
            ],
            cwd=tmp_path,
            env=subprocess_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
        )
        for seed in (0, 1)
    ]
    for proc in procs:
        out, _ = proc.communicate(timeout=120)
        assert proc.returncode == 0, out.decode()[-3000:]
    c = client(uri)
    exp = c.get_experiment_by_name("sweeps")
    children = c.search_runs([exp.experiment_id], filter_string="tags.hydra_job_num = '0'")
    assert sorted(r.data.tags["seed"] for r in children) == ["0", "1"]
    (parent,) = parents(c, exp.experiment_id, str(sweep_dir))
    for run in children:
        assert run.data.tags["mlflow.parentRunId"] == parent.info.run_id
        assert run.info.status == "FINISHED"
    assert (tmp_path / "mlruns" / "sweeps").is_dir()


def test_tracking_off_does_nothing(tmp_path):
    code = """
import sys
from pathlib import Path
from pipeline.tracking import check_tracking, tracked_run
off = {"enabled": False, "uri": None, "experiment": "urf-study", "sweep_id": None}
check_tracking(off)
with tracked_run(off, {"seed": 0}) as tracker:
    tracker.log_history([{"step": 1, "train/return": 0.0}])
    tracker.log_metrics({"eval/success_rate": 1.0})
    tracker.log_outputs(Path("missing"))
assert tracker.run_id is None and not tracker.enabled
assert "mlflow" not in sys.modules, "tracking=off imported mlflow"
"""
    subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=subprocess_env(), check=True, timeout=60
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("uri", "match"),
    [
        ("file:///tmp/mlruns", "unsupported scheme 'file'"),
        ("databricks", "unsupported scheme ''"),
        ("postgresql://u@h/db", "unsupported scheme 'postgresql'"),
        ("sqlite:///no/such/dir/m.db", "does not exist"),
        ("sqlite://", "write a file path"),
    ],
)
def test_check_tracking_rejects_bad_uris(uri, match):
    with pytest.raises(ValueError, match=match) as e:
        check_tracking(local(uri, "e"))
    assert uri in str(e.value)


def test_check_tracking_fails_fast_on_a_dead_server():
    uri = f"http://127.0.0.1:{free_port()}"
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="not reachable") as e:
        check_tracking(local(uri, "e"))
    assert time.perf_counter() - t0 < 5
    message = str(e.value)
    assert uri in message and "mlflow server" in message and "tracking=local" in message
    assert "\n" not in message


def test_check_tracking_accepts_sqlite_and_off(tmp_path):
    check_tracking(local(f"sqlite:///{tmp_path}/m.db", "e"))
    check_tracking({"enabled": False, "uri": "nonsense://"})
    assert list(tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def server(tmp_path_factory, template_db):
    """A real ``mlflow server`` on a free port (the template database), for this module's tests.

    Yields its URI and its directory (``server0.log``, ``artifacts0/``); stopped afterwards.
    """
    root = tmp_path_factory.mktemp("server")
    shutil.copy(template_db, root / "server0.db")
    with mlflow_servers(root, ()) as (port,):
        yield f"http://127.0.0.1:{port}", root


@pytest.mark.slow
def test_real_server(server, out_dir):
    uri, root = server
    logged_before = len((root / "server0.log").read_text())  # the server serves other tests too
    tracking = local(uri, "server-exp")
    check_tracking(tracking)
    cfg = {"arena": {"name": "open"}, "agent": {"name": "qlearning"}, "seed": 0}
    with tracked_run({**tracking, "sweep_id": "s"}, cfg) as tracker:
        tracker.log_outputs(out_dir)
    c = client(uri)
    run = c.get_run(tracker.run_id)
    assert run.info.status == "FINISHED" and run.data.params["arena.name"] == "open"
    assert len(c.get_metric_history(tracker.run_id, "perf/steps_per_s")) == N_POINTS + 1
    (parent,) = parents(c, run.info.experiment_id, "s")
    assert run.data.tags["mlflow.parentRunId"] == parent.info.run_id
    names = {a.path for a in c.list_artifacts(tracker.run_id)}
    assert {"q_table.npz", "metrics.json", ".hydra", CONFIG_ARTIFACT} <= names
    # the 1400 history points and 4 final metrics went in batches, not one request each
    access = (root / "server0.log").read_text()[logged_before:]
    assert 2 <= access.count("POST /api/2.0/mlflow/runs/log-batch") <= 5
    stored = [p for p in (root / "artifacts0").rglob("q_table.npz") if tracker.run_id in p.parts]
    assert len(stored) == 1 and stored[0].read_bytes() == (out_dir / "q_table.npz").read_bytes()


@pytest.mark.slow
def test_a_deleted_experiment_on_a_server_is_refused_before_the_job_runs(server):
    uri, _ = server
    c = client(uri)
    exp_id = c.create_experiment("deleted-on-server")
    c.delete_experiment(exp_id)
    with pytest.raises(ValueError, match=f"is deleted: restore it .*--experiment-id {exp_id}"):
        check_tracking(local(uri, "deleted-on-server"))
    check_tracking(local(uri, "not-deleted"))  # a missing experiment is created later: fine
