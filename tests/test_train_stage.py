"""The train stage end to end on a tiny budget, through Hydra."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from support import TINY_DQN, check_train_outputs, compose_config, run_forked, run_module

from pipeline.core.io import load_npz
from pipeline.core.staging import STAGE_RECORD
from pipeline.core.writers import process_tag
from pipeline.stages.train import run

REPO = Path(__file__).resolve().parents[1]
TINY = [
    "tracking=off",
    "agent.total_steps=4000",
    "arena.copies=8",
    "eval.episodes=16",
    "eval.trajectories=4",
    "agent.select_every_steps=2000",
    "agent.select_episodes=8",
]


config = compose_config


def test_train_run_writes_every_artefact(tmp_path):
    cfg = config("arena=corridor", f"out_dir={tmp_path}", *TINY)
    saved = check_train_outputs(tmp_path, run(cfg), "q_table.npz")
    assert saved["train/steps"] == 4000 and saved["eval/episodes"] == 16
    meta, arrays = load_npz(tmp_path / "q_table.npz")
    assert arrays["q"].shape == (20480, 3)
    assert meta["arena"]["name"] == "corridor"
    assert meta["discretisation"]["dist_edges"] == [0.5, 1.0, 2.0, 3.0]
    assert not list(tmp_path.glob(".*.tmp*")) and not list(tmp_path.glob(".q_table*"))


def test_same_seed_same_numbers(tmp_path):
    a = run(config(f"out_dir={tmp_path}/a", "seed=3", *TINY))
    b = run(config(f"out_dir={tmp_path}/b", "seed=3", *TINY))
    qa = load_npz(tmp_path / "a/q_table.npz")[1]["q"]
    qb = load_npz(tmp_path / "b/q_table.npz")[1]["q"]
    assert np.array_equal(qa, qb)
    assert a["eval/mean_steps"] == b["eval/mean_steps"]


def cli(*args, cwd):
    """The train stage's command line in a fresh process."""
    return run_module("pipeline.stages.train", *args, cwd=cwd)


def forked_cli(*args, cwd):
    """The same command line in a fork of a process that has imported the stage's code.

    It behaves as :func:`cli` (support.run_forked) without the seconds a fresh Python spends
    on imports: the refusals below use it.
    """
    return run_forked("pipeline.stages.train", *args, cwd=cwd)


def test_cli_trains_and_writes_out_dir(tmp_path):
    out = tmp_path / "run"
    proc = cli(
        "arena=wall_hole", "agent=qlearning", "seed=0", f"out_dir={out}", *TINY, cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    assert (out / "metrics.json").is_file() and (out / ".hydra" / "config.yaml").is_file()


def files(directory: Path) -> dict[str, bytes]:
    """Every file under ``directory`` (relative path -> contents)."""
    return {
        str(p.relative_to(directory)): p.read_bytes() for p in directory.rglob("*") if p.is_file()
    }


def test_a_rerun_replaces_out_dir_whole(tmp_path):
    out = tmp_path / "run"
    run(config(f"out_dir={out}", *TINY))
    assert (out / "q_table.npz").is_file()
    run(config(f"out_dir={out}", *TINY, *TINY_DQN))  # another agent, another model file
    assert (out / "q_net.pt").is_file() and not (out / "q_table.npz").exists()
    assert json.loads((out / STAGE_RECORD).read_text()) == {"stage": "train"}
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no staging or checkpoint left


def test_cli_a_refused_config_leaves_a_finished_out_dir_as_it_was(tmp_path):
    out = tmp_path / "run"
    assert cli(f"out_dir={out}", *TINY, cwd=tmp_path).returncode == 0
    before = files(out)
    assert ".hydra/overrides.yaml" in before and "train.log" in before
    proc = forked_cli(f"out_dir={out}", *TINY, "agent.gamma=1.5", cwd=tmp_path)
    assert proc.returncode != 0 and "agent.gamma must be in [0, 1)" in proc.stderr
    assert files(out) == before  # not even Hydra's record of the refused config
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_cli_refuses_an_out_dir_that_no_stage_wrote(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    proc = forked_cli(f"out_dir={out}", *TINY, cwd=tmp_path)
    assert proc.returncode != 0 and "holds files that no stage wrote" in proc.stderr
    assert files(out) == {"notes.txt": b"keep me"}
    assert "training obstacles" not in proc.stderr  # refused before any work


def last_line(proc) -> str:
    """The last line the process wrote to stderr (a refusal's ``error: ...``)."""
    lines = proc.stderr.strip().splitlines()
    return lines[-1] if lines else ""


def test_cli_refuses_a_checkpoint_dir_that_no_stage_made_and_keeps_it(tmp_path):
    out, mine = tmp_path / "results", tmp_path / "results.checkpoint"
    mine.mkdir()
    (mine / "n.txt").write_text("keep\n")
    proc = forked_cli(f"out_dir={out}", *TINY, cwd=tmp_path)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert last_line(proc) == (
        f"error: {mine} holds files that no stage wrote: remove it or choose another out_dir"
    )
    assert files(mine) == {"n.txt": b"keep\n"}
    assert [p.name for p in tmp_path.iterdir()] == [mine.name]  # no out_dir, nothing staged
    assert "training obstacles" not in proc.stderr  # refused before any work


@pytest.mark.parametrize("out_dir", ["", "/", ".", ".."])
def test_cli_an_out_dir_that_names_no_directory_is_one_line(tmp_path, out_dir):
    (tmp_path / "keep.txt").write_text("keep")
    proc = forked_cli(f"out_dir={out_dir}", *TINY, cwd=tmp_path)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert last_line(proc) == (
        f"error: out_dir {out_dir!r} must name a directory of its own: "
        "give out_dir a path such as runs/mine"
    )
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


#: A budget that keeps a run writing its out_dir for a few seconds: time to stop it (SIGSTOP)
#: while it holds the lock.
WRITING_STEPS = 40000


@pytest.fixture
def read_only(tmp_path):
    """A directory nobody may create files in: mode 0555, or for root (whom modes do not
    bind) immutable (``chattr +i``, skipped where the file system or capabilities refuse)."""
    path = tmp_path / "locked"
    path.mkdir()
    if os.geteuid() != 0:
        path.chmod(0o555)
        yield path
        path.chmod(0o755)
        return
    if subprocess.run(["chattr", "+i", str(path)], capture_output=True).returncode:
        pytest.skip("root, and chattr +i is refused here: no read-only directory to test")
    try:
        yield path
    finally:
        subprocess.run(["chattr", "-i", str(path)], check=True)


def test_cli_an_out_dir_whose_parent_is_read_only_is_one_line_before_any_work(tmp_path, read_only):
    proc = forked_cli(f"out_dir={read_only}/run", *TINY, cwd=tmp_path)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert last_line(proc) == (
        f"error: out_dir {read_only}/run: {read_only} is not writable: choose another out_dir "
        "or make it writable"
    )
    assert list(read_only.iterdir()) == []


@pytest.mark.slow
def test_cli_a_second_run_into_an_out_dir_being_written_is_refused(tmp_path):
    out, lock = tmp_path / "run", tmp_path / "run.stage-lock"
    budget = [a for a in TINY if not a.startswith("agent.total_steps")] + [
        f"agent.total_steps={WRITING_STEPS}"
    ]
    first = subprocess.Popen(
        [sys.executable, "-m", "pipeline.stages.train", f"out_dir={out}", "seed=1", *budget],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    try:
        deadline = time.monotonic() + 120
        while not lock.is_file():  # the first run has started writing
            assert first.poll() is None and time.monotonic() < deadline, first.stderr.read()
            time.sleep(0.02)
        first.send_signal(signal.SIGSTOP)  # it holds out_dir until it goes on
        try:
            assert lock.is_file(), "the first run ended before it was stopped: raise its budget"
            second = forked_cli(f"out_dir={out}", "seed=2", *TINY, cwd=tmp_path)
            assert first.poll() is None
        finally:
            first.send_signal(signal.SIGCONT)
        _, err = first.communicate(timeout=300)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    host = process_tag().split("-")[1]
    assert second.returncode == 1 and "Traceback" not in second.stderr, second.stderr
    assert last_line(second) == (
        f"error: out_dir {out} is being written by process {first.pid} on {host} ({lock}): "
        f"wait for it to end, or remove {lock} if it has"
    )
    assert "training obstacles" not in second.stderr  # refused before any work
    assert first.returncode == 0, err
    assert json.loads((out / "metrics.json").read_text())["train/steps"] == WRITING_STEPS
    assert "seed=1" in (out / ".hydra" / "overrides.yaml").read_text()  # the first's result
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # the lock released


def test_cli_unknown_arena_lists_the_known_ones(tmp_path):
    proc = forked_cli("arena=maze", f"out_dir={tmp_path}/x", cwd=tmp_path)
    assert proc.returncode != 0
    assert "arena/maze" in proc.stderr and "corridor" in proc.stderr and "wall_hole" in proc.stderr
    assert not (tmp_path / "x").exists()


def test_cli_bad_parameter_fails_before_training(tmp_path):
    proc = forked_cli("agent.gamma=1.5", f"out_dir={tmp_path}/x", cwd=tmp_path)
    assert proc.returncode != 0
    assert "agent.gamma must be in [0, 1)" in proc.stderr
    assert not (tmp_path / "x" / "metrics.json").exists()
    assert "training obstacles" not in proc.stderr  # refused before any work


def test_cli_invalid_layout_is_refused_with_one_line(tmp_path):
    proc = forked_cli("arena.light=[9.0,9.0]", f"out_dir={tmp_path}/x", cwd=tmp_path)
    assert proc.returncode != 0
    assert "error: arena obstacles: light (9.0, 9.0) lies outside the boundary" in proc.stderr


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("agent.total_steps=abc", "'abc' of type 'str' could not be converted to Integer"),
        ("agent.alpah=0.1", "Could not override 'agent.alpah'"),
        ("parallel.workers=two", "'two' of type 'str' could not be converted to Integer"),
        ("tracking.enabled=maybe", "'maybe' is not a valid bool"),
    ],
)
def test_config_schema_refuses_wrong_types_and_unknown_keys(override, message):
    with pytest.raises(Exception) as refused:
        compose_config(override)
    text = f"{refused.value}\n{refused.value.__cause__}"
    assert override.split("=")[0] in text  # Hydra names the key
    assert message in text


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("agent.alpha_start=-0.5", "agent.alpha_start must be in \\[0, 1\\]"),
        ("agent.total_steps=-1", "agent.total_steps must be >= 1"),
        ("arena.copies=0", "arena.copies must be >= 1"),
    ],
)
def test_bad_values_are_refused_before_any_work(override, message):
    from pipeline.agents.training import build

    with pytest.raises(ValueError, match=message):
        build(compose_config(override))


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("agent.q_init=nan", "agent.q_init must be a finite number, got nan"),
        ("arena.cylinders.0.radius=inf", "arena.cylinders.0.radius must be a finite number"),
        ("eval.episodes=0", "eval.episodes must be >= 1, got 0"),
        ("eval.episodes=-1", "eval.episodes must be >= 1, got -1"),
        ("eval.trajectories=0", "eval.trajectories must be >= 1, got 0"),
        ("seed=-1", "seed must be >= 0, got -1"),
        ("parallel.workers=-1", "parallel.workers must be >= 0, got -1"),
        ("parallel.address=auto", "parallel.address=auto is set but parallel.workers is 0"),
        ("+agent.alpah=0.1", "agent.alpah: no such key"),  # Hydra's own hint for the above
        ("+arena.radius=0.1", "arena.radius: no such key"),
    ],
)
def test_values_no_stage_can_use_end_it_with_one_line_before_any_work(
    override, message, tmp_path, capsys
):
    """run_or_exit checks the values before the stage (and its MLflow run) starts."""
    from pipeline.runtime.lifecycle import run_or_exit

    started = []
    with pytest.raises(SystemExit) as ended:
        run_or_exit(started.append, config(f"out_dir={tmp_path}/x", *TINY, override))
    assert str(ended.value).startswith("error: ") and message in str(ended.value)
    assert "\n" not in str(ended.value) and started == []


def user_arena(tmp_path, name, text):
    """A user's arena file in a config dir of their own (``hydra.searchpath``)."""
    (tmp_path / "conf" / "arena").mkdir(parents=True, exist_ok=True)
    (tmp_path / "conf" / "arena" / f"{name}.yaml").write_text(text)
    return f"hydra.searchpath=[file://{tmp_path / 'conf'}]"


def test_cli_malformed_yaml_is_one_line_naming_the_file_and_line(tmp_path):
    searchpath = user_arena(tmp_path, "broken", "name: broken\nboundary: [0, 0, 4\nlight: [1, 1]\n")
    proc = forked_cli(searchpath, "arena=broken", f"out_dir={tmp_path}/x", cwd=tmp_path)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    path = tmp_path / "conf" / "arena" / "broken.yaml"
    assert proc.stderr.strip().endswith(
        f"error: {path}: line 3, column 6: malformed YAML "
        "(did not find expected ',' or ']'); fix the file"
    )
    assert not (tmp_path / "x").exists()


def test_cli_arena_without_a_light_names_the_key(tmp_path):
    text = (REPO / "conf/arena/open.yaml").read_text().replace("name: open", "name: dark")
    dark = "\n".join(line for line in text.splitlines() if not line.startswith("light:"))
    proc = forked_cli(
        user_arena(tmp_path, "dark", dark), "arena=dark", f"out_dir={tmp_path}/x", cwd=tmp_path
    )
    assert proc.returncode == 1
    assert proc.stderr.strip().endswith(
        "error: arena.light is missing: set it in its YAML file or with arena.light=..."
    )


def test_cli_help_offers_the_agents_and_not_their_schemas(tmp_path):
    proc = forked_cli("--help", cwd=tmp_path)
    assert proc.returncode == 0
    assert "agent=qlearning  (of dqn, qlearning)\n" in proc.stdout
    assert "_schema" not in proc.stdout
