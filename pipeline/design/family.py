"""Arena families: ``(family, params, seed)`` -> a checked :class:`~pipeline.arena.layout.Layout`.

A family (``conf/arena_family/<name>.yaml``) names its generator
(:mod:`pipeline.design.generators`), the boundary, start region and ``copies`` its layouts
share with the paper arena it generalises, the generator's ``fixed`` settings and its
``params``: each with ``low``, ``high``, ``default`` (and ``integer: true`` for counts), the
ranges a sweep draws from (:func:`param_space`). :func:`sample_layout` refuses a
parameter outside its range with a ``ValueError`` and a layout the task cannot be run in
with a :class:`~pipeline.arena.layout.LayoutError`: the checks of
:func:`~pipeline.arena.layout.validate_layout`, the light nearer than ``k_max`` to every
corner, and a collision-free path from every start to the light
(:func:`~pipeline.design.reach.unreachable`). :func:`write_arena` saves a layout as a
``conf/arena`` file. The command line (docs/environments.md)::

    python -m pipeline.design.family sample obstacles seed=3 count=5 --write conf/arena/x.yaml
    python -m pipeline.design.family params obstacles
    python -m pipeline.design.family promote multirun/design-.../designed-heldout.yaml

``promote`` checks an arena file (a search's best layout, :func:`promote`) and copies it
into ``conf/arena/``.
"""

import argparse
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pipeline.arena.layout import Layout, LayoutError, parse_layout, validate_layout
from pipeline.core.config import load_group
from pipeline.core.io import save_text
from pipeline.design.generators import GENERATORS
from pipeline.design.reach import unreachable


@dataclass(frozen=True)
class Param:
    """One parameter of a family: its closed range, default, and whether it is a count."""

    name: str
    low: float
    high: float
    default: float
    integer: bool = False


def load_family(name: str) -> dict[str, Any]:
    """``conf/arena_family/<name>.yaml`` as a dict (ValueError listing the known ones)."""
    return load_group("arena_family", name)


def param_space(family_cfg: Mapping[str, Any]) -> dict[str, Param]:
    """The family's parameters by name, as declared in its ``params`` block.

    Raises:
        ValueError: for a parameter whose default lies outside its range.

    """
    space = {}
    for key, spec in family_cfg["params"].items():
        p = Param(
            key,
            float(spec["low"]),
            float(spec["high"]),
            float(spec["default"]),
            bool(spec.get("integer", False)),
        )
        if not p.low <= p.default <= p.high:
            raise ValueError(
                f"family {family_cfg['name']}: parameter {key} has default {p.default} outside "
                f"[{p.low}, {p.high}]; fix conf/arena_family/{family_cfg['name']}.yaml"
            )
        space[key] = p
    return space


def resolve_params(family_cfg: Mapping[str, Any], params: Mapping[str, Any]) -> dict[str, float]:
    """Every parameter of the family: ``params`` where given, defaults elsewhere, range-checked.

    Raises:
        ValueError: one line naming an unknown key, or a value and the range it must lie in.

    """
    space, name = param_space(family_cfg), family_cfg["name"]
    unknown = sorted(set(params) - set(space))
    if unknown:
        raise ValueError(f"family {name}: unknown parameters {unknown}; known: {sorted(space)}")
    out = {}
    for key, p in space.items():
        try:
            value = float(params.get(key, p.default))
        except (TypeError, ValueError):
            raise ValueError(f"family {name}: {key}={params[key]!r} is not a number") from None
        if not p.low <= value <= p.high or (p.integer and value != round(value)):
            kind = "an integer in" if p.integer else "within"
            raise ValueError(
                f"family {name}: {key}={params[key]} must be {kind} [{p.low:g}, {p.high:g}]"
            )
        out[key] = int(value) if p.integer else value
    return out


def sample_layout(
    family_cfg: Mapping[str, Any],
    params: Mapping[str, Any],
    seed: int,
    name: str | None = None,
    robot: Mapping[str, Any] | None = None,
    rf: Mapping[str, Any] | None = None,
) -> Layout:
    """The family's layout for ``params`` (defaults for the rest) and ``seed``, checked.

    Args:
        family_cfg: a ``conf/arena_family`` mapping (:func:`load_family`).
        params: parameter values by name; missing ones take their default.
        seed: drives the generator's random choices (the same seed, the same layout).
        name: the layout's name; default ``<family>_<seed>``.
        robot: a ``conf/robot`` mapping (its ``radius``); default ``conf/robot/default.yaml``.
        rf: a ``conf/rf`` mapping (``k_min``, ``k_max``); default ``conf/rf/universal.yaml``.

    Raises:
        ValueError: for a parameter outside its range or unknown.
        LayoutError: for a layout that cannot be built, is invalid or has no collision-free
            path from some start to the light; the message says why.

    """
    family = family_cfg["name"]
    generator = GENERATORS.get(family_cfg["generator"])
    if generator is None:
        raise ValueError(
            f"family {family}: unknown generator {family_cfg['generator']!r}; "
            f"known: {sorted(GENERATORS)}"
        )
    p = resolve_params(family_cfg, params)
    radius = float((robot or load_group("robot", "default"))["radius"])
    rf = rf or load_group("rf", "universal")
    k_min, k_max = float(rf["k_min"]), float(rf["k_max"])
    name = name or f"{family}_{seed}"
    try:
        cylinders, walls, light = generator(family_cfg, p, np.random.default_rng(seed))
    except LayoutError as e:
        raise LayoutError(f"arena {name} (family {family}): {e}") from None
    frame = {"name": name, "light": light}
    frame.update({k: family_cfg[k] for k in ("boundary", "start")})
    layout = replace(parse_layout(frame), cylinders=cylinders, walls=walls)
    check_solvable(layout, radius, k_min, k_max, float(family_cfg.get("resolution", 0.02)))
    return layout


def check_solvable(
    layout: Layout, robot_radius: float, k_min: float, k_max: float, resolution: float
) -> None:
    """Refuse a layout that is invalid, too large for ``k_max`` or has a start with no path.

    Raises:
        LayoutError: naming the first check that fails.

    """
    validate_layout(layout, robot_radius, k_min)
    xmin, ymin, xmax, ymax = layout.boundary
    corners = np.array([[xmin, ymin], [xmin, ymax], [xmax, ymin], [xmax, ymax]])
    far = float(np.hypot(*(corners - layout.light).T).max())
    if far >= k_max:
        raise LayoutError(
            f"arena {layout.name}: the light is {far:.2f} m from a corner, not below "
            f"k_max={k_max}: inside the boundary eq. 1 would pay -1"
        )
    why = unreachable(layout, robot_radius, k_min, resolution)
    if why:
        raise LayoutError(f"arena {layout.name}: {why}")


def arena_spec(layout: Layout, copies: int) -> dict[str, Any]:
    """``layout`` as a ``conf/arena`` mapping (``parse_layout`` of it gives ``layout`` back)."""
    return {
        "name": layout.name,
        "copies": int(copies),
        "boundary": list(layout.boundary),
        "light": list(layout.light),
        "start": {k: list(getattr(layout.start, k)) for k in ("x", "y", "yaw")},
        "cylinders": [{"centre": list(c.centre), "radius": c.radius} for c in layout.cylinders],
        "walls": [
            {"start": list(w.start), "end": list(w.end), "thickness": w.thickness}
            for w in layout.walls
        ],
    }


def write_arena(path: str | Path, layout: Layout, copies: int, note: str = "") -> None:
    """Save ``layout`` as a ``conf/arena`` YAML file (atomically), ``note`` as its header comment.

    The file's stem must be the layout's name: Hydra loads ``arena=<stem>``.
    """
    if Path(path).stem != layout.name:
        raise ValueError(f"arena file {path} must be named {layout.name}.yaml (the layout's name)")
    header = "".join(f"# {line}\n" for line in note.splitlines())
    save_text(path, header + yaml.safe_dump(arena_spec(layout, copies), sort_keys=False))


def promote(source: str | Path, arena_dir: str | Path, force: bool = False) -> Path:
    """Copy the arena file ``source`` into ``arena_dir`` once it is checked; the new path.

    The layout must parse, be valid and solvable for the default robot and the universal RF
    (:func:`check_solvable` at 0.02 m).

    Raises:
        ValueError: one line: ``source`` missing, or the target exists (without ``force``).
        LayoutError: the layout fails a check.

    """
    source, target = Path(source), Path(arena_dir) / Path(source).name
    if not source.is_file():
        raise ValueError(f"{source} does not exist: give the designed-<suite>.yaml of a search")
    if target.exists() and not force:
        raise ValueError(f"{target} exists already: remove it or pass --force to replace it")
    layout = parse_layout(yaml.safe_load(source.read_text()))
    rf = load_group("rf", "universal")
    radius = float(load_group("robot", "default")["radius"])
    check_solvable(layout, radius, float(rf["k_min"]), float(rf["k_max"]), 0.02)
    save_text(target, source.read_text())
    return target


def main(argv: Sequence[str] | None = None) -> None:
    """``sample``: one layout (figure, conf/arena file); ``params``: ranges; ``promote``."""
    ap = argparse.ArgumentParser(
        prog="python -m pipeline.design.family", description=__doc__.split("\n")[0]
    )
    ap.add_argument("command", choices=["sample", "params", "promote"])
    ap.add_argument("family", help="a conf/arena_family name (promote: an arena file)")
    ap.add_argument("overrides", nargs="*", help="seed=N name=NAME and parameters key=value")
    ap.add_argument("--write", metavar="YAML", help="save the layout as this conf/arena file")
    ap.add_argument("--figure", metavar="PNG", help="draw the layout into this file")
    ap.add_argument("--to", default="conf/arena", help="promote: the arena directory")
    ap.add_argument("--force", action="store_true", help="promote: replace an existing file")
    args = ap.parse_args(argv)
    if args.command == "promote":
        try:
            print(f"wrote {promote(args.family, args.to, args.force)}")
        except ValueError as e:  # LayoutError is one
            raise SystemExit(f"error: {e}") from None
        return
    cfg = load_family(args.family)
    if args.command == "params":
        for p in param_space(cfg).values():
            kind = " (integer)" if p.integer else ""
            print(f"{p.name}: [{p.low:g}, {p.high:g}] default {p.default:g}{kind}")
        return
    given = dict(o.split("=", 1) for o in args.overrides if "=" in o)
    seed, name = int(given.pop("seed", 0)), given.pop("name", None)
    if args.write and name is None:
        name = Path(args.write).stem
    try:
        params = resolve_params(cfg, given)
        layout = sample_layout(cfg, params, seed, name=name)
    except ValueError as e:
        raise SystemExit(str(e)) from None
    n_cyl, n_walls = len(layout.cylinders), len(layout.walls)
    print(f"{layout.name}: {n_cyl} cylinders, {n_walls} walls, light {layout.light}")
    if args.write:
        note = f"Sampled: family {args.family}, seed {seed}, params {params}\n"
        note += "(python -m pipeline.design.family)"
        write_arena(args.write, layout, int(cfg["copies"]), note)
        print(f"wrote {args.write}")
    if args.figure:
        from pipeline.arena.figures import layout_figure
        from pipeline.core.io import save_figure

        save_figure(
            args.figure, layout_figure(layout, float(load_group("rf", "universal")["k_min"]))
        )
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
