"""``python -m pipeline`` (or ``urf``): the commands, one line each; ``urf CMD ...`` runs one.

``urf train arena=corridor seed=0`` is ``python -m pipeline.stages.train arena=corridor
seed=0``: every command is a module run with ``python -m``.
"""

import runpy
import sys
from pathlib import Path

#: Command -> (the module ``python -m`` runs, what it does), in the order they are listed.
COMMANDS = {
    "train": ("pipeline.stages.train", "train one agent in one arena (Hypothesis 1)"),
    "extract": ("pipeline.stages.extract", "extract a skill's RF R' from a trained policy"),
    "retrain": ("pipeline.stages.retrain", "learn pi_M' on the skill MDP M' of an exit rule"),
    "verify": ("pipeline.stages.verify", "judge pi_M' against pi_M on the skill (Hypothesis 2)"),
    "transfer": ("pipeline.stages.transfer", "every policy in every arena, and the partial order"),
    "report": ("pipeline.stages.report", "the study's report: reports/index.md and its figures"),
    "design": ("pipeline.stages.design", "one candidate of the environment search (Optuna: -m)"),
    "design_report": ("pipeline.stages.design_report", "report a finished environment search"),
    "factors": ("pipeline.factors", "Hypothesis 2 factor by factor, on top of the study"),
    "hierarchy": ("pipeline.hierarchy", "the study's skills as options, against flat learners"),
    "order": ("pipeline.transfer", "the partial order over any arenas, training what is missing"),
    "family": ("pipeline.design.family", "arena families: their parameters, sampled layouts"),
    "scoring": ("pipeline.design.scoring", "suite scores of trained policies, CI over seeds"),
    "mdp": ("pipeline.mdp", "the exact finite-MDP check of eq. 3, and its solver timings"),
    "bench": ("pipeline.bench", "benchmarks: simulator, Ray scaling, DQN, start-up, the study"),
    "deps": ("pipeline.runtime.deps", "rewrite (or --check) dvc.yaml's code deps"),
}
ROOT = Path(__file__).resolve().parent


def source(module: str) -> Path:
    """The file ``python -m <module>`` runs."""
    path = ROOT.joinpath(*module.split(".")[1:])
    return path / "__main__.py" if path.is_dir() else path.with_suffix(".py")


def listing() -> str:
    """Every command with its module and its line."""
    width = max(map(len, COMMANDS))
    lines = ["usage: urf COMMAND [ARGS ...]   (or: python -m pipeline COMMAND [ARGS ...])", ""]
    lines += [f"  {cmd:<{width}}  {what}" for cmd, (_, what) in COMMANDS.items()]
    lines += ["", "Each COMMAND is python -m MODULE; its own help: urf train --help"]
    return "\n".join(lines)


def main(argv: list[str]) -> None:
    """List the commands, or run the one ``argv`` names with the rest of ``argv``."""
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(listing())
        return
    if argv[0] not in COMMANDS:
        sys.exit(f"error: no command {argv[0]!r}; known: {', '.join(COMMANDS)}")
    module = COMMANDS[argv[0]][0]
    sys.argv = [str(source(module)), *argv[1:]]
    runpy.run_module(module, run_name="__main__", alter_sys=True)


def cli() -> None:
    """The ``urf`` console script."""
    main(sys.argv[1:])


if __name__ == "__main__":
    cli()
