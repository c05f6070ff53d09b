"""The study as DVC runs it: a real ``dvc repro`` of the smoke study in a temporary clone."""

import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import yaml
from support import Chromium, mlflow_servers, stop

from pipeline.core.config import CONF_DIR
from pipeline.mdp.rules import RULE_NAMES as RULES

REPO = CONF_DIR.parent
ARENAS = ["obstacles", "corridor"]
AGENTS = ["qlearning", "dqn"]
SEEDS = [0, 1]
SKILL_STAGES = ("extract", "retrain", "verify")
pytestmark = pytest.mark.slow


def environment() -> dict[str, str]:
    """This interpreter's tools first on PATH, and bytecode on.

    Python writes its bytecode (``__pycache__/``) as on a user's machine, whatever this
    machine's ``PYTHONDONTWRITEBYTECODE``.
    """
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    env.pop("MLFLOW_TRACKING_URI", None)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def sh(cwd: Path, *args: str) -> str:
    """Run a command in ``cwd`` in :func:`environment`; its stdout."""
    done = subprocess.run(args, cwd=cwd, env=environment(), capture_output=True, text=True)
    assert done.returncode == 0, (
        f"{' '.join(args)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    )
    return done.stdout


def dvc(cwd: Path, *args: str) -> str:
    return sh(cwd, sys.executable, "-m", "dvc", *args)


def make_clone(dest: Path) -> Path:
    """The project's files (as git sees them) in a fresh git repo ``dest``: the smoke study."""
    listed = sh(REPO, "git", "ls-files", "--cached", "--others", "--exclude-standard", "-z")
    for name in filter(None, listed.split("\0")):
        if (REPO / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, dest / name)
    study = yaml.safe_load((dest / "conf/study.yaml").read_text())
    study.update(experiment="smoke", arenas=ARENAS, agents=AGENTS, skill_agents=AGENTS)
    study.update(seeds=SEEDS, units=[{"seed": 0, "floor": 1}, {"seed": 1, "floor": 0}])
    (dest / "conf/study.yaml").write_text(yaml.safe_dump(study))
    # smaller still than the smoke budget (these tests count stages, runs, files and keys,
    # whatever is learned): a tenth of extract's rollouts, a tenth of the selection episodes
    extract = (dest / "conf/extract.yaml").read_text()
    assert "\n  episodes: 1000 " in extract
    (dest / "conf/extract.yaml").write_text(
        extract.replace("\n  episodes: 1000 ", "\n  episodes: 100 ")
    )
    smoke = yaml.safe_load((dest / "conf/experiment/smoke.yaml").read_text())
    smoke["agent"]["select_episodes"] = 10
    (dest / "conf/experiment/smoke.yaml").write_text(
        "# @package _global_\n" + yaml.safe_dump(smoke)
    )
    hierarchy = yaml.safe_load((dest / "conf/hierarchy.yaml").read_text())
    hierarchy.update(size="smoke", skill_arenas=ARENAS)  # options of the smoke study's arenas
    (dest / "conf/hierarchy.yaml").write_text(yaml.safe_dump(hierarchy))
    sh(dest, "git", "init", "-q")
    sh(dest, "git", "add", "-A")
    sh(dest, "git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "smoke study")
    return dest


class SmokeStudy:
    """The smoke study's clone, and its first ``dvc repro`` running in the background.

    tests/conftest.py starts it before the session's first test and runs this module's tests
    last: the repro is most of this module's time, and the other tests run meanwhile (its
    stages are their own processes, in their own directory, with their own MLflow store).
    Its Ray is kept apart too: a test's Ray cluster (tests/test_ray_cluster.py) writes its
    address to ``/tmp/ray/ray_current_cluster``, where a stage's ``ray.init()`` would find
    it and join that cluster, so the repro has a Ray temp directory of its own (RAY_TMPDIR).
    """

    def __init__(self, root: Path) -> None:
        self.clone = make_clone(root / "clone")
        self._ray_tmp = Path(tempfile.mkdtemp(prefix="ray-"))  # short: Ray's socket paths
        self._out, self._err = root / "repro.out", root / "repro.err"
        with self._out.open("w") as out, self._err.open("w") as err:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "dvc", "repro"],
                cwd=self.clone,
                env={**environment(), "RAY_TMPDIR": str(self._ray_tmp)},
                stdout=out,
                stderr=err,
                start_new_session=True,  # stop() ends the stages too
            )

    def repro(self) -> str:
        """The repro's stdout, once it has ended (asserts it succeeded)."""
        code = self._proc.wait()
        out, err = self._out.read_text(), self._err.read_text()
        assert code == 0, f"dvc repro failed:\n{out[-3000:]}\n{err[-3000:]}"
        return out

    def stop(self) -> None:
        stop(self._proc)
        shutil.rmtree(self._ray_tmp, ignore_errors=True)


@pytest.fixture(scope="module")
def clone(smoke_study: SmokeStudy) -> Path:
    return smoke_study.clone


@pytest.fixture(scope="module")
def first_repro(smoke_study: SmokeStudy) -> str:
    return smoke_study.repro()


def test_repro_runs_every_stage_of_the_study_and_writes_the_report(clone, first_repro):
    ran = {
        line.split("'")[1] for line in first_repro.splitlines() if line.startswith("Running stage")
    }
    assert ran == {  # a stage per arena (train) or case: its seeds (and rules) are its jobs
        *(f"train@{a}" for a in ARENAS),
        *(f"{k}@{a}-{g}-near_obstacle" for k in SKILL_STAGES for a in ARENAS for g in AGENTS),
        "transfer",
        "report",
    }
    index = (clone / "reports/index.md").read_text()
    page = (clone / "reports/index.html").read_text()
    assert "data:image/png;base64," in page and 'src="fig1_arenas.png"' not in page
    figures = (
        "fig1_arenas",
        "fig2_trajectories",
        "fig3_skill_rf",
        "transfer",
        "agreement",
        "order",
    )
    for figure in figures:
        assert f"({figure}.png)" in index and (clone / f"reports/{figure}.png").is_file()
    summary = json.loads((clone / "reports/summary.json").read_text())
    assert set(summary) >= {f"h1/{a}/qlearning/success_rate" for a in ARENAS}
    for agent in AGENTS:  # the Hypothesis 2 verdict of every agent x rule, whatever it is
        for rule in RULES:
            assert summary[f"h2/{agent}/{rule}/verdict"] in ("pass", "fail")
            assert set(summary[f"h2/{agent}/{rule}/failed"]) <= {"a", "b", "c", "d"}
            for arena in ARENAS:
                assert summary[f"h2/{agent}/{rule}/{arena}/seeds"] == len(SEEDS)
                lo, hi = (summary[f"h2/{agent}/{rule}/{arena}/d_success_{b}"] for b in ("lo", "hi"))
                assert lo <= summary[f"h2/{agent}/{rule}/{arena}/d_success"] <= hi
    assert "The verdict: does pi_M' match pi_M" in index
    for agent in AGENTS:  # where the one-step losses are, and R' at the exits they lead to
        for figure in (f"h2_losses_{agent}_near_obstacle", f"h2_exits_{agent}_near_obstacle"):
            assert f"({figure}.png)" in index and (clone / f"reports/{figure}.png").is_file()
        assert f"**{agent}/exit_value**, R' where pi_M' loses most: obstacles:" in index
    transfer = json.loads((clone / "artifacts/transfer/transfer.json").read_text())
    assert set(transfer) == set(AGENTS)
    assert set(transfer["dqn"]) == set(ARENAS)
    assert set(transfer["dqn"]["obstacles"]) == {*ARENAS, "open"}
    order = json.loads((clone / "artifacts/transfer/order.json").read_text())
    assert set(order) == set(AGENTS) and "## Which environment teaches what" in index
    assert order["dqn"]["arenas"] == ARENAS and order["dqn"]["seeds"] == len(SEEDS)


HIERARCHY = ("options", "options_pi_m", "flat_qlearning", "flat_dqn")


def test_the_hierarchy_is_a_pipeline_of_its_own_on_top_of_the_study(clone, first_repro):
    assert "hierarchy" not in first_repro  # the study's `dvc repro` runs none of it
    out = dvc(clone, "repro", "hierarchy/dvc.yaml")
    ran = {line.split("'")[1] for line in out.splitlines() if line.startswith("Running stage")}
    assert (
        ran
        == {  # and nothing of the study, which is up to date
            *(f"hierarchy/dvc.yaml:options@{n}" for n in HIERARCHY[:2]),
            *(f"hierarchy/dvc.yaml:flat@{n}" for n in HIERARCHY[2:]),
            "hierarchy/dvc.yaml:zero_shot",
            "hierarchy/dvc.yaml:report",
        }
    )
    report = clone / "artifacts/hierarchy/report"
    summary = json.loads((report / "summary.json").read_text())
    for learner in HIERARCHY:  # every measure of every learner, whatever it learned
        key = f"hierarchy/gauntlet/{learner}"
        assert summary[f"{key}/seeds"] == summary[f"{key}/held_out_seeds"] == len(SEEDS)
        for what in ("success", "steps_to_0.9", "held_out"):
            assert summary[f"{key}/{what}_lo"] <= summary[f"{key}/{what}"]
            assert summary[f"{key}/{what}"] <= summary[f"{key}/{what}_hi"]
        assert 0 <= summary[f"{key}/auc"] <= 1 and summary[f"{key}/steps_to_0.9"] > 0
    assert summary["hierarchy/gauntlet/speedup_seeds"] == len(SEEDS)
    assert {k for k in summary if k.count("/zero_shot/") and not k.endswith("_seeds")} == {
        f"hierarchy/gauntlet/zero_shot/{a}" for a in ARENAS
    }
    assert "| options |" in (report / "hierarchy.md").read_text()
    assert (report / "curves.png").stat().st_size and (report / "choices.png").stat().st_size
    from mlflow.tracking import MlflowClient

    client = MlflowClient(f"sqlite:///{clone / 'mlflow.db'}")
    (exp,) = client.search_experiments(filter_string="name = 'urf-hierarchy'")
    runs = client.search_runs([exp.experiment_id], max_results=100)
    (parent,) = [r for r in runs if r.data.tags.get("is_parent") == "true"]
    assert parent.data.tags["sweep_id"] == "hierarchy-gauntlet"
    children = [r for r in runs if r is not parent]
    assert sorted((r.data.tags["agent"], r.data.tags["seed"]) for r in children) == sorted(
        (n.removeprefix("flat_") if n.startswith("flat_") else n, str(s))
        for n in HIERARCHY
        for s in SEEDS
    )
    for r in children:  # each with its learning curve
        assert r.info.status == "FINISHED"
        assert r.data.tags["mlflow.parentRunId"] == parent.info.run_id
        curve = client.get_metric_history(r.info.run_id, "train/greedy_success_rate")
        assert len(curve) == 2  # a point every eval_every steps of the budget
    again = dvc(clone, "repro", "hierarchy/dvc.yaml")
    assert "Running stage" not in again


def test_the_transfer_diagonal_repeats_each_policys_own_evaluation(clone, first_repro):
    with (clone / "artifacts/transfer/transfer.csv").open() as f:
        rows = list(csv.DictReader(f))
    for arena, agent in ((a, g) for a in ARENAS for g in AGENTS):
        own = json.loads(
            (clone / f"artifacts/train/{arena}/{agent}-seed0/metrics.json").read_text()
        )
        (diagonal,) = [
            r for r in rows if r["agent"] == agent and r["trained_in"] == r["evaluated_in"] == arena
        ]
        assert float(diagonal["success_rate"]) == own["eval/success_rate"]
        assert float(diagonal["mean_steps"]) == own["eval/mean_steps"]


def test_every_run_in_mlflow_says_what_it_found_and_where_it_belongs(clone, first_repro):
    from mlflow.tracking import MlflowClient

    client = MlflowClient(f"sqlite:///{clone / 'mlflow.db'}")
    (exp,) = client.search_experiments(filter_string="name = 'urf-smoke'")
    runs = client.search_runs([exp.experiment_id], max_results=1000)
    (parent,) = [r for r in runs if r.data.tags.get("is_parent") == "true"]  # the study's
    assert parent.data.tags["sweep_id"] == "study-urf-study"
    runs = [r for r in runs if r is not parent]
    assert {r.data.tags["mlflow.parentRunId"] for r in runs} == {parent.info.run_id}
    by_stage = {}
    for r in runs:
        by_stage.setdefault(r.data.tags["stage"], []).append(r)
        assert r.info.status == "FINISHED"
        assert (
            r.data.tags["mlflow.source.name"] == f"python -m pipeline.stages.{r.data.tags['stage']}"
        )
        assert r.data.tags["mlflow.note.content"]  # the headline, in the runs table
    assert {s: len(v) for s, v in by_stage.items()} == {
        "train": len(ARENAS) * len(AGENTS) * len(SEEDS),
        "extract": len(ARENAS) * len(AGENTS) * len(SEEDS),
        "retrain": len(ARENAS) * len(AGENTS) * len(SEEDS) * len(RULES),
        "verify": len(ARENAS) * len(AGENTS) * len(SEEDS),
        "transfer": 1,
        "report": 1,
    }
    assert all(r.data.tags["mlflow.note.content"].startswith("success ") for r in by_stage["train"])
    assert {(r.data.tags["skill"], r.data.tags["rule"]) for r in by_stage["retrain"]} == {
        ("near_obstacle", rule) for rule in RULES
    }
    ids = {s: {r.info.run_id for r in v} for s, v in by_stage.items()}
    for r in by_stage["verify"]:  # each names the runs that wrote its inputs
        assert r.data.tags["upstream.train_dir"] in ids["train"]
        assert r.data.tags["upstream.extract_dir"] in ids["extract"]
        assert {r.data.tags[f"upstream.retrain_dirs.{rule}"] for rule in RULES} <= ids["retrain"]
    (transfer,) = by_stage["transfer"]
    cells = {k for k in transfer.data.metrics if k.startswith("transfer/")}
    assert len(cells) == len(AGENTS) * len(ARENAS) * (len(ARENAS) + 1)  # + the open arena
    (report,) = by_stage["report"]
    assert report.data.tags["mlflow.note.content"].startswith("H2: ")
    index = (clone / "reports/index.md").read_text()  # each table row names its run
    assert "| MLflow run |" in index
    seed0 = [r for r in by_stage["train"] if r.data.tags["seed"] == "0"]
    assert all(f"`{r.info.run_id[:8]}`" in index for r in seed0)


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
RUN_NAMES = (  # the run names in the table's rows, top to bottom
    "Array.from(document.querySelectorAll('.ag-row a[href*=\"/runs/\"]'), a => a.textContent)"
)


@pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("CI"),
    reason="no chromium here (CI installs Debian's package: .ci/run)",
)
def test_the_mlflow_ui_nests_every_stages_run_under_the_study(clone, first_repro, tmp_path):
    """A real ``mlflow server`` on the study's mlflow.db, a real browser on its runs table.

    The documented URL shows the study's parent run alone, collapsed (MLflow 3.18 keeps
    which rows are expanded in the browser, not in the URL); one click on its expander
    lists every stage's run beneath it, and the parent's page lists them as its child runs.
    With ``URF_SCREENSHOTS`` set, it saves the expanded table as mlflow_study_runs.png.
    """
    from mlflow.tracking import MlflowClient

    client = MlflowClient(f"sqlite:///{clone / 'mlflow.db'}")
    (exp,) = client.search_experiments(filter_string="name = 'urf-smoke'")
    runs = client.search_runs([exp.experiment_id], max_results=1000)
    (parent,) = [r for r in runs if r.data.tags.get("is_parent") == "true"]
    children = {r.info.run_name: r.data.tags["stage"] for r in runs if r is not parent}
    shutil.copy2(clone / "mlflow.db", tmp_path / "server0.db")  # the artefacts stay in clone/
    with mlflow_servers(tmp_path, ()) as (port,):
        browser = Chromium(CHROMIUM, tmp_path / "profile", size=(1400, 2000))
        try:
            base = f"http://127.0.0.1:{port}/#/experiments/{exp.experiment_id}"
            browser.goto(f"{base}?workflowType=machine_learning")  # the URL docs/tracking.md gives
            browser.wait_for(f"{RUN_NAMES}.length > 0")
            collapsed = browser.js(RUN_NAMES)
            matching = re.search(r"(\d+)\s+matching runs", browser.js("document.body.innerText"))
            browser.js(  # the expander in the parent's own cell
                f"Array.from(document.querySelectorAll('.ag-row a'))"
                f".find(a => a.textContent === {json.dumps(parent.info.run_name)})"
                ".closest('[role=gridcell]').querySelector('button').click()"
            )
            browser.wait_for(f"{RUN_NAMES}.length >= {len(runs)}")
            expanded = browser.js(RUN_NAMES)
            if folder := os.environ.get("URF_SCREENSHOTS"):
                browser.screenshot(Path(folder).resolve() / "mlflow_study_runs.png")
            browser.goto(f"{base}/runs/{parent.info.run_id}?workflowType=machine_learning")
            browser.wait_for(  # the list loads after the page
                f"{json.dumps(sorted(children))}.some(name => "
                "(document.body.innerText.split('Child runs')[1] || '').includes(name))"
            )
            parent_page = browser.js("document.body.innerText")
        finally:
            browser.close()
    assert parent.info.run_name == "sweep study-urf-study"
    assert collapsed == [parent.info.run_name]  # one row: the study
    assert int(matching.group(1)) == len(runs)  # ... that holds all its runs
    assert expanded[0] == parent.info.run_name and sorted(expanded[1:]) == sorted(children)
    assert set(children.values()) == {"train", "extract", "retrain", "verify", "transfer", "report"}
    for name, stage in children.items():  # every run's name begins with its stage
        assert name == stage or name.startswith(f"{stage}-"), name
    listed = parent_page.split("Child runs", 1)[1].split("Load more")[0]  # the newest ten
    names = {line.strip(", ") for line in listed.splitlines()} - {""}
    assert {"report", "transfer"} <= names <= set(children)


def test_a_second_repro_runs_nothing_and_the_status_is_clean(clone, first_repro):
    again = dvc(clone, "repro")
    assert "Running stage" not in again
    assert "Data and pipelines are up to date" in dvc(clone, "status")


def test_a_forced_train_with_the_same_policies_leaves_every_stage_below_it_current(
    clone, first_repro
):
    out = clone / "artifacts" / "train" / ARENAS[0]

    def files() -> dict[str, bytes]:  # the stage's DVC output, as DVC hashes it
        return {str(p.relative_to(out)): p.read_bytes() for p in out.rglob("*")
                if p.is_file() and p.name not in ("timings.json", "timings.csv")}  # fmt: skip

    before, timings = files(), (out / "qlearning-seed0" / "timings.json").read_text()
    forced = dvc(clone, "repro", "--force", "--single-item", f"train@{ARENAS[0]}")
    assert f"Running stage 'train@{ARENAS[0]}'" in forced
    assert files() == before  # bit for bit: policies, curves, figures, metrics
    assert (out / "qlearning-seed0" / "timings.json").read_text() != timings  # a new run
    assert "Data and pipelines are up to date" in dvc(clone, "status")


def test_bytecode_beside_the_code_changes_no_stage(clone, first_repro):
    # every module imported with bytecode on, as a user's Python does: __pycache__/ appears
    # beside the code the stages depend on, and no stage is changed by it
    every = "import importlib, pkgutil, pipeline\n" + (
        "for m in pkgutil.walk_packages(pipeline.__path__, 'pipeline.'):\n"
        "    if not m.name.endswith('__main__'): importlib.import_module(m.name)"
    )
    sh(clone, sys.executable, "-c", every)
    assert list((clone / "pipeline" / "agents").rglob("*.pyc")), "no bytecode was written"
    assert "Data and pipelines are up to date" in dvc(clone, "status")


def test_editing_one_arena_marks_only_its_stages_and_the_summaries(clone, first_repro):
    path = clone / "conf/arena/corridor.yaml"
    original = path.read_text()
    try:
        path.write_text(original.replace("copies: 64", "copies: 32"))
        changed = set(json.loads(dvc(clone, "status", "--json")))
    finally:
        path.write_text(original)
    assert changed == {
        "train@corridor",
        *(f"{stage}@corridor-{agent}-near_obstacle" for stage in SKILL_STAGES for agent in AGENTS),
        "transfer",  # every policy in every arena
        "report",  # Fig. 1 draws every arena
    }


def test_metrics_and_plots_show_the_study(clone, first_repro, tmp_path):
    metrics = json.loads(dvc(clone, "metrics", "show", "--json"))
    files = next(iter(metrics.values()))["data"]
    assert "eval/success_rate" in json.dumps(
        files["artifacts/train/obstacles/qlearning-seed0/metrics.json"]
    )
    assert "h1/obstacles/qlearning/success_rate" in json.dumps(files["reports/summary.json"])
    dvc(clone, "plots", "show", "-o", str(tmp_path / "plots"))
    page = (tmp_path / "plots/index.html").read_text(encoding="utf-8")
    assert "<script src=" not in page  # the project's page: vega inline, works offline
    for plot in (*(f"learning_curves_{agent}" for agent in AGENTS), "agreement"):
        assert f"vegaEmbed('#{plot}'" in page


@pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("CI"),
    reason="no chromium here (CI installs Debian's package: .ci/run)",
)
def test_the_learning_curves_page_draws_every_arena_and_seed_in_a_browser(
    clone, first_repro, tmp_path
):
    """``dvc plots show``'s page, offline, in a real browser: one line per run, named."""
    dvc(clone, "plots", "show", "-o", str(tmp_path / "plots"))
    browser = Chromium(CHROMIUM, tmp_path / "profile")
    drawn = {}
    try:
        browser.goto((tmp_path / "plots/index.html").as_uri())
        for agent in AGENTS:
            svg = f"document.querySelector('#learning_curves_{agent} svg')"
            browser.wait_for(f"{svg} && {svg}.querySelectorAll('.role-legend-label text').length")
            labels = f"{svg}.querySelectorAll('.role-legend-label text')"
            lines = f"{svg}.querySelectorAll('.mark-line path').length"
            drawn[agent] = browser.js(f"[Array.from({labels}, t => t.textContent), {lines}]")
    finally:
        browser.close()
    for agent, (labels, lines) in drawn.items():  # every arena and seed, not seed 0 alone
        runs = sorted(label for label in labels if label != "workspace")  # the revision's
        assert runs == sorted(f"{a}/{agent}-seed{s}" for a in ARENAS for s in SEEDS)
        assert lines == len(ARENAS) * len(SEEDS)


def test_the_factors_run_on_top_of_the_study_and_judge_under_the_calibrated_margins(
    clone, first_repro, tmp_path
):
    out, report = tmp_path / "factors", tmp_path / "reports"
    command = [
        sys.executable, "-m", "pipeline.factors", "factors=[commit,oracle_rf]",
        f"study_dir={clone}/artifacts", f"out_dir={out}", f"report_dir={report}",
        f"arenas={json.dumps(ARENAS)}", f"seeds={json.dumps(SEEDS)}", "agents=[qlearning]",
        "experiment=smoke", "commit.hold=5",
    ]  # fmt: skip
    first = subprocess.run(command, capture_output=True, text=True, timeout=900, cwd=clone)
    assert first.returncode == 0, first.stderr[-2000:]
    summary = json.loads((report / "summary.json").read_text())
    assert summary["factors"] == ["study", "commit", "oracle_rf"]
    for factor, rule in (("study", "paper"), ("commit", "exit_value"), ("oracle_rf", "oracle")):
        key = f"h2_ablation/{factor}/qlearning/{rule}"
        assert summary[f"{key}/verdict"] in ("pass", "fail")
        assert (
            summary[f"{key}/d_success_lo"]
            <= summary[f"{key}/d_success"]
            <= summary[f"{key}/d_success_hi"]
        )
        assert summary[f"h2_ablation/{factor}/qlearning/floor/verdict"] in ("pass", "fail")
    # hold 0 is the study's own composite: it replays the verify stage's returns exactly
    assert summary["h2_ablation/commit/qlearning/paper/hold0_max_return_diff"] == 0.0
    kinds = [k for k in summary if k.startswith("h2_ablation/commit/qlearning/paper/kinds_hold5/")]
    assert sum(summary[k] for k in kinds) == len(ARENAS) * len(SEEDS) * 40  # every paired start
    table = out / "oracle_rf/retrain/corridor-qlearning-near_obstacle/oracle-seed1/exit_table.npz"
    assert table.is_file() and (report / "factors.png").stat().st_size > 0
    assert "## commit" in (report / "factors.md").read_text()
    again = subprocess.run(command, capture_output=True, text=True, timeout=900, cwd=clone)
    assert again.returncode == 0 and "started" not in again.stderr  # every job was done
    assert json.loads((report / "summary.json").read_text()) == summary
