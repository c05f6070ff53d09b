"""The code a stage runs, read off the import graph: what ``dvc.yaml`` lists as its deps.

``python -m pipeline.runtime.deps`` rewrites the code deps of every stage of the pipeline
files (:data:`PIPELINES`: the study's ``dvc.yaml`` and the hierarchy's) (the
``pipeline/...`` lines at the head of its ``deps``) from the import graph; ``--check`` only
says whether they are current (``tests/test_dvc_deps.py`` runs it). A stage's code is every
module its entry point (``python -m pipeline.stages.<name>``, or a package's ``__main__``) imports,
transitively: imports inside functions too, the packages that hold them (their
``__init__`` runs first) and the modules that code names as strings (the agent registry's
plugins). A package all of whose modules are needed is listed as its directory.

The import graph is read with :mod:`ast` (nothing is imported), so it also serves
``tests/test_architecture.py``.
"""

import argparse
import ast
import re
import sys
from collections.abc import Iterable
from pathlib import Path

#: The repository: ``pipeline/`` and ``dvc.yaml`` are in it.
REPO = Path(__file__).resolve().parents[2]
#: The pipeline files, relative to :data:`REPO`: the study (``dvc repro``) and the
#: hierarchy on top of it (``dvc repro hierarchy/dvc.yaml``; its stages run from the root).
PIPELINES = ("dvc.yaml", "hierarchy/dvc.yaml")
#: A module named in a string literal, e.g. ``"pipeline.agents.dqn.plugin"`` or
#: ``"pipeline.agents.dqn.config:DQNConfig"`` (the registry's plugins).
NAMED = re.compile(r"""["'](pipeline(?:\.\w+)+)(?::\w+)?["']""")


def module_files(root: Path = REPO) -> dict[str, Path]:
    """Every module of ``pipeline/`` by its dotted name (a package by its ``__init__``)."""
    files = {}
    for path in sorted((root / "pipeline").rglob("*.py")):
        parts = path.relative_to(root).with_suffix("").parts
        files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return files


def imports(path: Path, known: Iterable[str], named: bool = True) -> set[str]:
    """The project modules ``path`` imports (``from a import b``: ``a.b`` if a module).

    Imports inside functions count; with ``named``, so do module names in string literals
    (with the package's ``__main__``, which ``python -m <package>`` runs).
    """
    known = set(known)
    text = path.read_text()
    found: set[str] = set()
    if named:
        found = {name for name in NAMED.findall(text) if name in known}
        # a package named in a string may be run as ``python -m <package>`` (the tracker is)
        found |= {f"{n}.__main__" for n in found if f"{n}.__main__" in known}
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{alias.name}" for alias in node.names] + [node.module]
        else:
            continue
        found |= {n for n in names if n in known}
    return found


def import_graph(root: Path = REPO, named: bool = True) -> dict[str, set[str]]:
    """Module -> the project modules it imports (itself excluded); ``named``: :func:`imports`."""
    files = module_files(root)
    return {m: imports(p, files, named) - {m} for m, p in files.items()}


def closure(module: str, graph: dict[str, set[str]]) -> set[str]:
    """``module`` and every module it needs: its imports, transitively, and their packages."""
    seen: set[str] = set()
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        parts = name.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts)) if ".".join(parts[:i]) in graph]
        todo += graph.get(name, ())
    return seen


def code_deps(module: str, root: Path = REPO) -> list[str]:
    """The paths a stage run as ``python -m <module>`` depends on, relative to ``root``.

    A directory stands for a package whose every module is needed; a package's entry
    point is its ``__main__``.
    """
    graph = import_graph(root)
    files = module_files(root)
    if f"{module}.__main__" in files:
        module = f"{module}.__main__"
    needed = {files[m].relative_to(root).as_posix() for m in closure(module, graph)}
    dirs = sorted(
        {p.relative_to(root).as_posix() for p in (root / "pipeline").rglob("*") if p.is_dir()},
        key=lambda d: d.count("/"),
    )
    deps = set(needed)
    for d in dirs:
        inside = {p.relative_to(root).as_posix() for p in (root / d).rglob("*.py")}
        if inside and inside <= needed and not any(d.startswith(k + "/") for k in deps):
            deps = {f for f in deps if not f.startswith(d + "/")} | {d}
    return sorted(deps)


STAGE = re.compile(r"^  (\w+):")
ENTRY = re.compile(r"python -m (pipeline(?:\.\w+)+)")
CODE_DEP = re.compile(r"^      - pipeline/")


def rewrite(text: str, root: Path = REPO) -> str:
    """``dvc.yaml``'s text with each stage's code deps as :func:`code_deps` gives them.

    A stage's code deps are the ``- pipeline/...`` lines right after its ``deps:`` line.
    """
    lines, out = text.splitlines(keepends=True), []
    module, i = None, 0
    while i < len(lines):
        line = lines[i]
        if STAGE.match(line):
            module = None
        if module is None and (found := ENTRY.search(line)):
            module = found.group(1)
        out.append(line)
        i += 1
        if line.strip().startswith("deps:") and module is not None:
            while i < len(lines) and CODE_DEP.match(lines[i]):
                i += 1
            out += [f"      - {dep}\n" for dep in code_deps(module, root)]
    return "".join(out)


def main(argv: list[str] | None = None) -> None:
    """Rewrite (or ``--check``) the code deps of every pipeline file."""
    ap = argparse.ArgumentParser(prog="python -m pipeline.runtime.deps", description=__doc__)
    ap.add_argument("--check", action="store_true", help="only say whether they are current")
    args = ap.parse_args(argv)
    for name in PIPELINES:
        path = REPO / name
        text = path.read_text()
        new = rewrite(text)
        if args.check:
            if new != text:
                sys.exit(
                    f"{name}: the code deps differ from the import graph: run python -m "
                    "pipeline.runtime.deps"
                )
            print(f"{name}: every stage's code deps match the import graph")
            continue
        path.write_text(new)
        print(f"{name}: code deps " + ("rewritten" if new != text else "already current"))


if __name__ == "__main__":
    main()
