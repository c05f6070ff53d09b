"""The import graph of ``pipeline/`` (read with ``ast``): no cycle, no import upwards.

The layers are those of ``docs/design.md`` ("Layers"), lowest first; a module may import
from its own layer or a lower one. Imports inside functions count too.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "pipeline"

LAYERS = [
    ("pipeline.io", "pipeline.config", "pipeline.study"),
    ("pipeline.rewards", "pipeline.mdp"),
    ("pipeline.arena", "pipeline.parallel", "pipeline.tracking", "pipeline.plots"),
    ("pipeline.skills",),
    ("pipeline.agents",),
    (
        "pipeline.report",
        "pipeline.h2_report",
        "pipeline.order",
        "pipeline.order_report",
        "pipeline.sweep",
        "pipeline.bench",
        "pipeline.schema",
        "pipeline.scoring",
        "pipeline.design",
    ),
    ("pipeline.stages", "pipeline.order_study", "pipeline"),  # the root registers the envs
]


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def imports(path: Path, known: set[str]) -> set[str]:
    """The project modules that ``path`` imports (``from a import b``: ``a.b`` if a module)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{alias.name}" for alias in node.names] + [node.module]
        else:
            continue
        found |= {n for n in names if n in known}
    return found


def layer(module: str) -> int:
    best = max(
        (len(prefix), i)
        for i, prefixes in enumerate(LAYERS)
        for prefix in prefixes
        if module == prefix or module.startswith(prefix + ".")
    )
    return best[1]


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {m: imports(p, known) - {m} for m, p in mods.items()}


def test_every_module_has_a_layer():
    for module in modules():
        layer(module)  # max() of an empty sequence fails


def test_no_module_imports_from_a_higher_layer():
    upward = [
        f"{m} (layer {layer(m) + 1}) imports {d} (layer {layer(d) + 1})"
        for m, deps in graph().items()
        for d in sorted(deps)
        if layer(d) > layer(m) and m != "pipeline"
    ]
    assert not upward, "\n".join(upward)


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


def test_the_layers_are_those_of_the_design_doc():
    text = (ROOT.parent / "docs" / "design.md").read_text()
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    for prefixes in LAYERS:
        for prefix in prefixes:
            if prefix != "pipeline":
                assert f"`{prefix}`" in section, prefix
