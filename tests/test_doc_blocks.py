"""The code blocks of the docs marked ``<!-- runnable -->`` run as written.

A marked block is the fenced ``python`` or ``bash`` block on the line after the marker. Each
runs in a fresh directory (so what it writes lands there), Python with ``python -c``, bash
with ``bash -euo pipefail -c``; mark only blocks that take seconds.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
MARKED = re.compile(r"^<!-- runnable -->\n```(\w+)\n(.*?)^```$", re.M | re.S)


def runnable_blocks(text: str) -> list[tuple[str, str]]:
    """``(language, code)`` of every marked block of a markdown text."""
    return [(m.group(1), m.group(2)) for m in MARKED.finditer(text)]


def run_block(language: str, code: str, cwd: Path) -> subprocess.CompletedProcess:
    command = {"python": [sys.executable, "-c"], "bash": ["bash", "-euo", "pipefail", "-c"]}
    return subprocess.run(
        [*command[language], code],
        cwd=cwd,
        env={**os.environ, "PYTHONPATH": str(REPO)},  # this checkout
        capture_output=True,
        text=True,
        timeout=300,
    )


BLOCKS = [
    pytest.param(language, code, id=f"{doc.relative_to(REPO)}#{i}")
    for doc in DOCS
    for i, (language, code) in enumerate(runnable_blocks(doc.read_text()))
]


def test_the_docs_mark_runnable_blocks_in_python_and_bash():
    assert len(BLOCKS) >= 4
    assert {p.values[0] for p in BLOCKS} <= {"python", "bash"}


@pytest.mark.parametrize(("language", "code"), BLOCKS)
def test_a_runnable_block_runs_as_written(language, code, tmp_path):
    done = run_block(language, code, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]


def test_a_broken_block_fails(tmp_path):
    text = "Intro.\n\n<!-- runnable -->\n```bash\necho fine\nfalse\necho never\n```\n"
    ((language, code),) = runnable_blocks(text)
    done = run_block(language, code, tmp_path)
    assert done.returncode == 1 and done.stdout == "fine\n"
    python = run_block("python", "from pipeline.mdp import skill_mdp\nskill_mdp(None)", tmp_path)
    assert python.returncode == 1 and "Error" in python.stderr.splitlines()[-1]


def test_an_unmarked_block_is_not_run():
    assert runnable_blocks("```python\nraise SystemExit(1)\n```\n") == []
