"""``python -m pipeline.bench sim [--arena A] [--seconds S] [--threads N]``."""

import argparse

from pipeline.bench import sim


def main(argv: list[str] | None = None) -> None:
    """Parse the command line and run the chosen benchmark."""
    parser = argparse.ArgumentParser(prog="python -m pipeline.bench")
    sub = parser.add_subparsers(dest="bench", required=True)
    p_sim = sub.add_parser("sim", help="simulator robot-steps/s for K = 1, 16, 64, 256")
    p_sim.add_argument("--arena", default="obstacles")
    p_sim.add_argument("--ks", default="1,16,64,256", help="comma-separated K values")
    p_sim.add_argument("--seconds", type=float, default=3.0, help="time per measurement")
    p_sim.add_argument(
        "--threads",
        type=int,
        default=1,
        help="PyBullet ray-batch threads (1: one core, 0: all cores)",
    )
    args = parser.parse_args(argv)
    if args.bench == "sim":
        try:
            ks = [int(k) for k in args.ks.split(",")]
        except ValueError:
            parser.error(f"--ks must be comma-separated integers, got {args.ks!r}")
        if any(k < 1 for k in ks) or args.seconds <= 0:
            parser.error("--ks values must be >= 1 and --seconds > 0")
        sim.main(args.arena, ks, args.seconds, args.threads)


if __name__ == "__main__":
    main()
