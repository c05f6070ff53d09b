"""``python -m pipeline.mdp check|bench``: eq. 3 on random MDPs, and solver timings.

Examples::

    python -m pipeline.mdp check --states 30 --actions 4 --trials 500 --seed 0
    python -m pipeline.mdp bench
"""

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from typing import NoReturn

from pipeline.mdp.bench import run_bench
from pipeline.mdp.check import format_table, run_check
from pipeline.mdp.random_mdps import MIN_STATES


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _int_at_least(low: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be at least {low}, got {value}")
        return value

    return parse


def _discount(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1), got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m pipeline.mdp``."""
    parser = _Parser(
        prog="python -m pipeline.mdp", description="eq. 3 on random MDPs, and solver timings"
    )
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    check = commands.add_parser(
        "check",
        help="agreement of M' with M on random MDPs",
        description="Build M' for a random skill of random MDPs (eq. 3 and exit_value) and "
        "compare its optimal policy with M's on the skill.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    check.add_argument(
        "--states", type=_int_at_least(MIN_STATES), default=30, help="states of each random MDP"
    )
    check.add_argument("--actions", type=_int_at_least(1), default=4, help="actions per state")
    check.add_argument(
        "--trials",
        type=_int_at_least(1),
        default=500,
        help="random MDPs (each with a random skill)",
    )
    check.add_argument("--seed", type=_int_at_least(0), default=0, help="RNG seed")
    check.add_argument("--gamma", type=_discount, default=0.9, help="discount, in [0, 1)")
    bench = commands.add_parser(
        "bench",
        help="time q_values, skill_mdp, estimate_mdp",
        description="Time the finite-MDP solvers on one large random MDP.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    bench.add_argument(
        "--states", type=_int_at_least(MIN_STATES), default=20_000, help="states of the MDP"
    )
    bench.add_argument("--actions", type=_int_at_least(1), default=5, help="actions per state")
    bench.add_argument(
        "--successors", type=_int_at_least(2), default=4, help="successor states per (s, a)"
    )
    bench.add_argument("--gamma", type=_discount, default=0.99, help="discount, in [0, 1)")
    bench.add_argument(
        "--transitions",
        type=_int_at_least(1),
        default=3_000_000,
        help="sampled transitions for estimate_mdp",
    )
    bench.add_argument("--seed", type=_int_at_least(0), default=0, help="RNG seed")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    args = build_parser().parse_args(argv)
    start = time.perf_counter()
    if args.command == "check":
        rows = run_check(args.states, args.actions, args.trials, args.seed, gamma=args.gamma)
        print(
            f"{args.trials} random MDPs per family: {args.states} states, {args.actions} "
            f"actions, gamma {args.gamma}, seed {args.seed}\n"
        )
        print(format_table(rows))
    else:
        lines = run_bench(
            args.states, args.actions, args.successors, args.gamma, args.transitions, args.seed
        )
        print("\n".join(lines))
    print(f"\nfinished in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
