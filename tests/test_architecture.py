"""The import graph of ``pipeline/`` (read with ``ast``) against the module map.

The map is the table of ``docs/design.md`` ("Module map"): a package per feature, each in
one layer, lowest first. A module may import from its own layer or a lower one; imports
inside functions count too (the graph is :func:`pipeline.runtime.deps.import_graph`, the
one that gives dvc.yaml its deps). No module sits at the package root but ``__init__`` and
``__main__``, and the module graph has no cycle.
"""

import re
from pathlib import Path

import pytest

from pipeline.runtime.deps import import_graph

ROOT = Path(__file__).resolve().parents[1] / "pipeline"
DESIGN = ROOT.parent / "docs" / "design.md"


def module_map() -> dict[str, int]:
    """``{package: layer}`` from the module map's table in docs/design.md."""
    section = DESIGN.read_text().split("## Module map", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| (\d+) \| `(pipeline\.\w+)` \|", section, flags=re.M)
    return {package: int(layer) for layer, package in rows}


def package(module: str) -> str:
    """``pipeline.<feature>`` of a module (the root itself for ``pipeline``/``__main__``)."""
    return ".".join(module.split(".")[:2]) if module.count(".") else module


def graph() -> dict[str, set[str]]:
    """Python imports only: a module named in a string runs in a process of its own."""
    return import_graph(ROOT.parent, named=False)


def test_the_root_holds_only_init_and_main():
    loose = sorted(
        p.name for p in ROOT.glob("*.py") if p.name not in {"__init__.py", "__main__.py"}
    )
    assert not loose, f"modules at the package root: {loose}"


def test_every_package_is_in_the_module_map_and_every_entry_exists():
    packages = {p.parent.name for p in ROOT.glob("*/__init__.py")}
    mapped = {name.split(".")[1] for name in module_map()}
    assert packages == mapped, (
        f"only on disk: {packages - mapped}, only in the map: {mapped - packages}"
    )


def test_no_package_imports_from_a_higher_layer():
    layers = module_map()
    upward = [
        f"{m} (layer {layers[package(m)]}) imports {d} (layer {layers[package(d)]})"
        for m, deps in graph().items()
        if package(m) in layers
        for d in sorted(deps)
        if package(d) in layers and layers[package(d)] > layers[package(m)]
    ]
    assert not upward, "\n".join(upward)


def test_agents_know_nothing_of_the_skill_experiment():
    leaks = [
        f"{m} imports {d}"
        for m, deps in graph().items()
        if package(m) == "pipeline.agents"
        for d in sorted(deps)
        if package(d) == "pipeline.skills"
    ]
    assert not leaks, "\n".join(leaks)


def test_no_stage_imports_another_stage():
    crossing = [
        f"{m} imports {d}"
        for m, deps in graph().items()
        if m.startswith("pipeline.stages.")
        for d in sorted(deps)
        if d.startswith("pipeline.stages.")
    ]
    assert not crossing, "\n".join(crossing)


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the directed graph ``edges`` as a list of nodes, or None."""
    state: dict[str, int] = {}  # 1: on the stack, 2: done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_the_import_graph_has_no_cycle():
    # a package's __init__ re-exporting its own modules is not a cycle of the design
    edges = {m: {d for d in deps if not m.startswith(d + ".")} for m, deps in graph().items()}
    cycle = find_cycle(edges)
    assert cycle is None, " -> ".join(cycle)


@pytest.mark.parametrize(
    ("edges", "cycle"),
    [
        ({"a": {"b"}, "b": {"c"}, "c": set()}, None),
        ({"a": {"b"}, "b": {"c"}, "c": {"a"}}, ["a", "b", "c", "a"]),
        ({"a": {"a"}}, ["a", "a"]),
    ],
)
def test_find_cycle_on_hand_made_graphs(edges, cycle):
    assert find_cycle(edges) == cycle
