"""``python -m pipeline``: every command listed with its line, and run by name."""

import subprocess
import sys

from pipeline.__main__ import COMMANDS, source


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pipeline", *args], capture_output=True, text=True)


def test_the_listing_names_every_command_with_its_line():
    out = run().stdout
    for cmd, (_, what) in COMMANDS.items():
        assert f"  {cmd} " in out and what in out


def test_every_command_is_a_module_python_can_run():
    for cmd, (module, _) in COMMANDS.items():
        assert source(module).is_file(), f"{cmd}: {module}"


def test_a_command_runs_its_module_with_the_arguments():
    done = run("family", "params", "obstacles")
    assert done.returncode == 0, done.stderr
    assert "count" in done.stdout  # the obstacles family's parameters


def test_an_unknown_command_is_one_line_naming_the_known_ones():
    done = run("tarin")
    assert done.returncode == 1
    assert done.stderr.strip() == f"error: no command 'tarin'; known: {', '.join(COMMANDS)}"
