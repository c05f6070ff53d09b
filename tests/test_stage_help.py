"""Every stage's ``--help``: purpose, inputs and outputs, settings, two examples, < 60 lines."""

import importlib
import sys

import pytest

from pipeline.__main__ import COMMANDS
from pipeline.runtime.lifecycle import cli, may_track
from pipeline.runtime.stage_help import examples, groups, plain, settings
from pipeline.tracking import tracker

STAGES = [module for module, _ in COMMANDS.values() if module.startswith("pipeline.stages.")]
STAGES.remove("pipeline.stages.design_report")  # an argparse command, not a Hydra stage


def stage_help_text(module: str, monkeypatch, capsys) -> str:
    stage = importlib.import_module(module)
    monkeypatch.setattr(sys, "argv", [module, "--help"])
    cli(stage.main)
    return capsys.readouterr().out


@pytest.mark.parametrize("module", STAGES)
def test_a_stage_help_says_what_it_does_reads_and_writes_with_examples(module, monkeypatch, capsys):
    text = stage_help_text(module, monkeypatch, capsys)
    lines = text.splitlines()
    assert lines[0].startswith(f"usage: python -m {module} ")
    assert len(lines) < 60
    assert "out_dir" in text  # where it writes
    shown = lines[lines.index("Examples:") + 1 :]
    assert sum(line.startswith(f"  python -m {module}") for line in shown) >= 2
    assert "``" not in text and ":func:" not in text  # plain text, not reST


@pytest.mark.parametrize("module", STAGES)
def test_a_stage_help_starts_no_tracker(module, monkeypatch, capsys):
    monkeypatch.setattr(tracker, "_spare", None)
    stage_help_text(module, monkeypatch, capsys)
    assert tracker._spare is None


@pytest.mark.parametrize("flag", ["--cfg", "-c", "--info", "--hydra-help", "--shell-completion"])
def test_hydra_views_that_only_print_start_no_tracker(flag):
    assert may_track([flag, "job"]) is False


def test_the_help_lists_only_the_groups_the_stage_composes():
    listed = [group for group, _, _ in groups("verify")]
    assert listed == ["arena", "agent", "robot", "rf", "skill", "tracking", "experiment"]
    assert "family" not in listed and "study_jobs" not in listed


def test_settings_are_the_top_level_keys_with_their_comments(tmp_path):
    (tmp_path / "s.yaml").write_text(
        "# header\n#   python -m pipeline.stages.s a=1\ndefaults:\n  - _self_\n"
        "seed: 0   # drives it\nout_dir: x\nblock:\n  inner: 1\nhydra:\n  run: {}\n"
    )
    assert settings("s", tmp_path) == ["seed = 0  # drives it", "out_dir = x", "block = {...}"]
    assert examples("s", tmp_path) == ["python -m pipeline.stages.s a=1"]


def test_plain_unwraps_rest_roles_and_literals():
    assert plain("Reads ``out_dir`` (:func:`~pipeline.core.io.save_npz`).") == (
        "Reads out_dir (save_npz)."
    )
