"""Evaluation suites: a named, seeded set of held-out layouts and their fixed starts.

A suite (``conf/suite/<name>.yaml``) names arena families (or holds family mappings of
its own), how many layouts to draw from
each (``count``), how many evaluation starts each layout gets (``starts``) and a ``seed``.
Layout ``i`` of family ``f`` and its starts come from a generator seeded with
``(seed, f, i)`` alone, so a suite is the same on every machine and adding a family leaves
the others' layouts as they were. With ``params: sampled`` each layout draws every
parameter uniformly within the family's range (integers: each value equally likely); with
``params: default`` only the generator's seed changes. A draw the family refuses
(unsolvable, or more cylinders than sites) is drawn again, up to ``attempts`` times.

:func:`suite_score` runs a greedy policy from every start of every layout.
"""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.evaluate import Policy, evaluate
from pipeline.arena.layout import Layout, LayoutError
from pipeline.core.config import load_group
from pipeline.design.family import arena_spec, load_family, param_space, sample_layout


@dataclass(frozen=True)
class Suite:
    """The layouts of a suite, each with its start poses (n, 3) and the parameters it drew."""

    name: str
    layouts: tuple[Layout, ...]
    starts: tuple[np.ndarray, ...]
    params: tuple[dict[str, float], ...]


def draw_params(family_cfg: Mapping[str, Any], rng: np.random.Generator) -> dict[str, float]:
    """Every parameter of the family drawn uniformly within its range."""
    return {
        p.name: int(rng.integers(p.low, p.high + 1))
        if p.integer
        else float(rng.uniform(p.low, p.high))
        for p in param_space(family_cfg).values()
    }


def build_suite(
    suite_cfg: Mapping[str, Any],
    robot: Mapping[str, Any] | None = None,
    rf: Mapping[str, Any] | None = None,
) -> Suite:
    """The suite's layouts and starts (see the module docstring).

    Raises:
        ValueError: for a bad ``params`` mode, or a family none of whose ``attempts``
            draws gives a usable layout (the last refusal quoted).

    """
    name, mode = suite_cfg["name"], suite_cfg.get("params", "sampled")
    if mode not in ("sampled", "default"):
        raise ValueError(f"suite {name}: params must be 'sampled' or 'default', got {mode!r}")
    count, n_starts = int(suite_cfg["count"]), int(suite_cfg["starts"])
    attempts = int(suite_cfg.get("attempts", 20))
    layouts, starts, drawn = [], [], []
    for f, entry in enumerate(suite_cfg["families"]):
        cfg = load_family(entry) if isinstance(entry, str) else entry
        family = cfg["name"]
        for i in range(count):
            rng = np.random.default_rng([int(suite_cfg["seed"]), f, i])
            for _ in range(attempts):
                params = draw_params(cfg, rng) if mode == "sampled" else {}
                try:
                    layout = sample_layout(
                        cfg, params, int(rng.integers(2**31)), f"{name}-{family}-{i:02d}", robot, rf
                    )
                    break
                except LayoutError as e:
                    why = str(e)
            else:
                raise ValueError(
                    f"suite {name}: family {family} gave no usable layout {i} in {attempts} "
                    f"draws (last: {why}); raise attempts or narrow the family's ranges"
                )
            layouts.append(layout)
            starts.append(layout.start.sample(rng, n_starts))
            drawn.append(params)
    return Suite(name, tuple(layouts), tuple(starts), tuple(drawn))


def load_suite(
    name: str, robot: Mapping[str, Any] | None = None, rf: Mapping[str, Any] | None = None
) -> Suite:
    """The suite of ``conf/suite/<name>.yaml``."""
    return build_suite(load_group("suite", name), robot, rf)


def suite_score(
    policy: Policy,
    suite: Suite,
    robot: Mapping[str, Any] | None = None,
    rf: Mapping[str, Any] | None = None,
    copies: int = 64,
    num_threads: int = 1,
) -> dict[str, np.ndarray]:
    """Per layout name, the success (bool, one per start) of ``policy`` run greedily.

    ``robot`` and ``rf`` must be those the policy was trained with (its meta);
    defaults: the ``conf/`` files. ``copies`` arena copies run at a time (the outcome
    does not depend on it); ``num_threads``: PyBullet's ray-batch threads (0: all cores).
    A policy that keeps a state per arena copy (a high level running options) has a
    ``bind(batch)`` method, and each layout's batch gets its own bound policy.
    """
    out = {}
    for layout, starts in zip(suite.layouts, suite.starts, strict=True):
        batch = make_arena_batch(
            arena_spec(layout, 1), min(copies, len(starts)), robot, rf, num_threads
        )
        try:
            bound = policy.bind(batch) if hasattr(policy, "bind") else policy
            out[layout.name] = evaluate(batch, bound, starts, record=0).success
        finally:
            batch.close()
    return out
