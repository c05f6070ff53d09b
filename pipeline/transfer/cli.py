"""The partial order over any arenas: train the policies that are missing, then the transfer.

``python -m pipeline.transfer --artifacts DIR --arenas A,B,... [--agents qlearning,dqn]
[--seeds 0,1,2] [--out DIR] [--train KEY=VALUE]... [--dry-run] [KEY=VALUE ...]``

For every arena, agent and seed it looks for the train stage's model in
``<artifacts>/train/<arena>/<agent>-seed<seed>/`` (:func:`pipeline.core.paths.train_dir`, the
study's own layout, so the study's policies can sit there already). It runs
``python -m pipeline.stages.train`` for each one that is missing, then
``python -m pipeline.stages.transfer`` over all of them into ``--out`` (default
``<artifacts>/transfer``): ``order.json`` and ``order.png`` order every arena given
(docs/order.md). Each command is printed before it runs; ``--dry-run`` only prints them.

The trailing ``KEY=VALUE`` overrides go to both stages (``tracking=off``,
``experiment=smoke``, ``eval.episodes=...``); a ``--train`` one (``--train
agent.total_steps=...``, once per override) to the train stage only. An unknown arena or
agent, or an empty list, is refused in one line before anything runs; a stage that fails
stops the rest.
"""

import argparse
import shlex
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from pipeline.agents import registry
from pipeline.core.config import known_options
from pipeline.core.paths import train_dir

#: One policy of the order: agent, the arena it is trained in, training seed.
Policy = tuple[str, str, int]


def check_names(arenas: Sequence[str], agents: Sequence[str], seeds: Sequence[int]) -> None:
    """Refuse an unknown arena or agent, a repeated name, or an empty list (one line each).

    Raises:
        ValueError: naming the problem and what would fix it.

    """
    for what, given in (("arenas", arenas), ("agents", agents), ("seeds", seeds)):
        if not given:
            raise ValueError(f"no {what} given: name at least one with --{what}")
        if len(set(given)) < len(given):
            raise ValueError(f"--{what} names one twice: {list(given)}")
    if len(arenas) < 2:
        raise ValueError(f"an order needs two arenas at least, got {list(arenas)}")
    unknown = [a for a in arenas if a not in known_options("arena")]
    if unknown:
        raise ValueError(
            f"unknown arenas {unknown}: add conf/arena/<name>.yaml"
            f" (python -m pipeline.design.family sample ... --write);"
            f" known: {', '.join(known_options('arena'))}"
        )
    for agent in agents:
        registry.get(agent)  # ValueError listing the known agents


def missing(
    artifacts: Path, arenas: Sequence[str], agents: Sequence[str], seeds: Sequence[int]
) -> list[Policy]:
    """The policies whose train stage's model file is not under ``artifacts`` yet."""
    return [
        (agent, arena, seed)
        for agent in agents
        for arena in arenas
        for seed in seeds
        if not (train_dir(arena, agent, seed, artifacts) / model_file(agent)).is_file()
    ]


def model_file(agent: str) -> str:
    """The file the train stage of ``agent`` writes its model to."""
    return registry.get(agent).model_file("train")


def as_list(values: Sequence[object]) -> str:
    """A Hydra list override's value: ``[a,b,c]``."""
    return "[" + ",".join(str(v) for v in values) + "]"


def train_command(policy: Policy, artifacts: Path, overrides: Sequence[str]) -> list[str]:
    """The train stage's command line for ``policy``, into its ``train_dir``."""
    agent, arena, seed = policy
    out = train_dir(arena, agent, seed, artifacts)
    return [
        sys.executable, "-m", "pipeline.stages.train",
        f"arena={arena}", f"agent={agent}", f"seed={seed}", f"out_dir={out}", *overrides,
    ]  # fmt: skip


def transfer_command(
    artifacts: Path,
    out: Path,
    arenas: Sequence[str],
    agents: Sequence[str],
    seeds: Sequence[int],
    overrides: Sequence[str],
) -> list[str]:
    """The transfer stage's command line: every policy in every arena, and the order."""
    return [
        sys.executable, "-m", "pipeline.stages.transfer", f"artifacts={artifacts}",
        f"study.arenas={as_list(arenas)}", f"study.agents={as_list(agents)}",
        f"study.seeds={as_list(seeds)}", f"study.seed={seeds[0]}", f"out_dir={out}", *overrides,
    ]  # fmt: skip


def plan(args: argparse.Namespace) -> list[list[str]]:
    """Every command to run, in order: the missing trainings, then the transfer."""
    artifacts = Path(args.artifacts)
    check_names(args.arenas, args.agents, args.seeds)
    trains = [
        train_command(p, artifacts, [*args.overrides, *args.train])
        for p in missing(artifacts, args.arenas, args.agents, args.seeds)
    ]
    out = Path(args.out) if args.out else artifacts / "transfer"
    transfer = transfer_command(
        artifacts, out, args.arenas, args.agents, args.seeds, args.overrides
    )
    return [*trains, transfer]


def names(text: str) -> list[str]:
    """``a,b,c`` -> ``["a", "b", "c"]`` (a comma list keeps the trailing overrides apart)."""
    return [n for n in text.split(",") if n]


def parser() -> argparse.ArgumentParser:
    """The command line of :func:`main`."""
    ap = argparse.ArgumentParser(
        prog="python -m pipeline.transfer", description=__doc__.split("\n")[0]
    )
    ap.add_argument("--artifacts", required=True, help="holds train/<arena>/<agent>-seed<s>/")
    ap.add_argument("--arenas", type=names, required=True, help="conf/arena names: a,b,c")
    ap.add_argument("--agents", type=names, default=["qlearning"], help="default qlearning")
    ap.add_argument(
        "--seeds", type=lambda t: [int(s) for s in names(t)], default=[0, 1, 2], help="0,1,2"
    )
    ap.add_argument("--out", help="the transfer's out_dir (default <artifacts>/transfer)")
    ap.add_argument(
        "--train", action="append", default=[], metavar="KEY=VALUE", help="train only; repeat"
    )
    ap.add_argument("--dry-run", action="store_true", help="print the commands, run none")
    ap.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="for both stages")
    return ap


def main(argv: Sequence[str] | None = None) -> None:
    """Print and run the plan; a refused input or a failed stage ends with one line."""
    args = parser().parse_args(argv)
    try:
        commands = plan(args)
    except ValueError as e:
        raise SystemExit(f"error: {e}") from None
    for i, command in enumerate(commands, 1):
        print(f"[{i}/{len(commands)}] {shlex.join(command)}", flush=True)
        if not args.dry_run and subprocess.run(command).returncode != 0:
            raise SystemExit(f"error: step {i} failed: {shlex.join(command[1:4])}")
