"""``python -m pipeline.transfer``: trains only the missing policies, then orders every arena."""

import json

import pytest

from pipeline.core.paths import train_dir
from pipeline.transfer.cli import main, missing, parser, plan

ARENAS = "open,sample-corridor-2"  # the two quickest arenas to train in


def test_an_unknown_arena_is_refused_in_one_line_before_anything_runs(tmp_path, capsys):
    with pytest.raises(SystemExit, match=r"^error: unknown arenas \['maze'\]: add conf/arena/"):
        main(["--artifacts", str(tmp_path), "--arenas", "open,maze"])
    assert not list(tmp_path.iterdir()) and not capsys.readouterr().out  # no command printed


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--arenas", "open"], "an order needs two arenas at least"),
        (["--arenas", "open,open"], "--arenas names one twice"),
        (["--arenas", "open,corridor", "--agents", "ppo"], "agent 'ppo' is unknown"),
        (["--arenas", "open,corridor", "--seeds", ","], "no seeds given"),
    ],
)
def test_bad_lists_are_refused(tmp_path, argv, message):
    with pytest.raises(ValueError, match=message):
        plan(parser().parse_args(["--artifacts", str(tmp_path), *argv]))


def test_a_policy_counts_as_trained_when_its_model_file_is_there(tmp_path):
    (train_dir("open", "qlearning", 1, tmp_path)).mkdir(parents=True)  # a run that never ended
    (train_dir("open", "qlearning", 0, tmp_path) / "q_table.npz").parent.mkdir(parents=True)
    (train_dir("open", "qlearning", 0, tmp_path) / "q_table.npz").write_bytes(b"")
    assert missing(tmp_path, ["open"], ["qlearning", "dqn"], [0, 1]) == [
        ("qlearning", "open", 1), ("dqn", "open", 0), ("dqn", "open", 1),
    ]  # fmt: skip


def test_it_trains_what_is_missing_then_orders_every_arena(tmp_path, capsys):
    argv = ["--artifacts", str(tmp_path), "--arenas", ARENAS, "--seeds", "0,1",
            "--train", "arena.copies=8", "experiment=smoke", "tracking=off"]  # fmt: skip
    main(argv)
    printed = [line for line in capsys.readouterr().out.splitlines() if line.startswith("[")]
    assert len(printed) == 5 and "pipeline.stages.transfer" in printed[-1]  # 2 x 2 trains
    assert all("arena.copies=8" in line for line in printed[:4])
    assert "arena.copies=8" not in printed[-1]  # a train-only override
    order = json.loads((tmp_path / "transfer" / "order.json").read_text())["qlearning"]
    assert order["arenas"] == ARENAS.split(",") and order["seeds"] == 2
    assert len(order["pairs"]) == 1 and order["unordered_targets"] == {}  # open is trained
    # the second time, every policy is there: only the transfer is left to run
    (command,) = plan(parser().parse_args(argv))
    assert command[2] == "pipeline.stages.transfer"
