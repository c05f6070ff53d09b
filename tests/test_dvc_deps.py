"""Each stage's code deps in dvc.yaml are what its entry point imports (the import graph)."""

import re

import pytest
import yaml

from pipeline.runtime.deps import (
    PIPELINES,
    REPO,
    closure,
    code_deps,
    import_graph,
    module_files,
    rewrite,
)


def stages_of(pipeline: str) -> dict[str, dict]:
    return yaml.safe_load((REPO / pipeline).read_text())["stages"]


def stage_entries(pipeline: str) -> dict[str, str]:
    """A pipeline file's stages and the module each one runs (``python -m <module>``; a
    package: its ``__main__``)."""
    files, entries = module_files(), {}
    for name, stage in stages_of(pipeline).items():
        module = re.search(r"python -m (pipeline(?:\.\w+)+)", stage["cmd"]).group(1)
        entries[name] = f"{module}.__main__" if f"{module}.__main__" in files else module
    return entries


def covered(path: str, deps: list[str]) -> bool:
    return any(path == d or path.startswith(d + "/") for d in deps)


@pytest.mark.parametrize("pipeline", PIPELINES)
def test_each_pipeline_lists_the_code_deps_the_import_graph_gives(pipeline):
    text = (REPO / pipeline).read_text()
    assert rewrite(text) == text, "run: python -m pipeline.runtime.deps"


@pytest.mark.parametrize("pipeline", PIPELINES)
def test_every_module_a_stage_imports_is_covered_by_its_deps(pipeline):
    stages = stages_of(pipeline)
    graph, files = import_graph(), module_files()
    for name, module in stage_entries(pipeline).items():
        deps = [d for d in stages[name]["deps"] if d.startswith("pipeline")]
        needed = {files[m].relative_to(REPO).as_posix() for m in closure(module, graph)}
        missing = sorted(p for p in needed if not covered(p, deps))
        assert not missing, f"{name}: {missing}"
        assert f"{module.replace('.', '/')}.py" in needed


def write(root, name, text=""):
    path = root / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_the_closure_follows_lazy_imports_packages_and_named_modules(tmp_path):
    write(tmp_path, "pipeline/__init__.py")
    write(tmp_path, "pipeline/stages/__init__.py")
    write(tmp_path, "pipeline/stages/a.py", "def f():\n    from pipeline.lib import b\n")
    write(tmp_path, "pipeline/lib/__init__.py")
    write(tmp_path, "pipeline/lib/b.py", 'PLUGIN = "pipeline.plug.c:Thing"\n')
    write(tmp_path, "pipeline/lib/unused.py")
    write(tmp_path, "pipeline/plug/__init__.py")
    write(tmp_path, "pipeline/plug/c.py", 'CHILD = ["-m", "pipeline.tool"]\n')
    write(tmp_path, "pipeline/tool/__init__.py")
    write(tmp_path, "pipeline/tool/__main__.py")
    assert code_deps("pipeline.stages.a", tmp_path) == [
        "pipeline/__init__.py",
        "pipeline/lib/__init__.py",
        "pipeline/lib/b.py",
        "pipeline/plug",
        "pipeline/stages",
        "pipeline/tool",
    ]
