"""Benchmarks.

``python -m pipeline.bench sim [--arena A] [--ks 1,16,64,256] [--seconds S] [--threads N]``
``python -m pipeline.bench scale [--arena A] [--workers 1,2] [--copies K] [--seconds S]``
``python -m pipeline.bench dqn [--arena A] [--workers 0,1,2] [--seconds S]``
``python -m pipeline.bench study [--dir D] [--interval S] [-- DVC REPRO ARGS]``
``python -m pipeline.bench startup --baseline DIR [--repeats N]``
``python -m pipeline.bench vector [--arena A] [--copies K] [--async-envs N] [--seconds S]``
"""

import argparse

from pipeline.bench import scale, sim
from pipeline.core.config import load_group


def _ints(parser: argparse.ArgumentParser, flag: str, text: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",")]
    except ValueError:
        values = []
    if not values or min(values) < 1:
        parser.error(f"{flag} must be comma-separated integers >= 1, got {text!r}")
    return values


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
    p_scale = sub.add_parser(
        "scale", help="a training job in-process, then on W = 1, 2 Ray workers"
    )
    p_scale.add_argument("--arena", default="obstacles")
    p_scale.add_argument("--workers", default="1,2", help="comma-separated W values")
    p_scale.add_argument("--copies", type=int, default=64, help="K copies per worker")
    p_scale.add_argument("--seconds", type=float, default=10.0, help="time per measurement")
    p_scale.add_argument("--round-ticks", type=int, default=50)
    p_dqn = sub.add_parser("dqn", help="DQN frames/s and gradient steps/s, W = 0, 1, 2")
    p_dqn.add_argument("--arena", default="obstacles")
    p_dqn.add_argument("--workers", default="0,1,2", help="comma-separated W (0: in-process)")
    p_dqn.add_argument("--seconds", type=float, default=10.0, help="time per measurement")
    p_study = sub.add_parser(
        "study", help="`dvc repro` of the study: wall time and busy cores per stage"
    )
    p_study.add_argument("--dir", default=".", help="a checkout of the project")
    p_study.add_argument("--interval", type=float, default=1.0, help="CPU sampling period, s")
    p_study.add_argument("dvc_args", nargs="*", help="passed to `dvc repro` (after --)")
    p_startup = sub.add_parser(
        "startup", help="a tiny tracked train, this checkout against another (e.g. main)"
    )
    p_startup.add_argument("--baseline", required=True, help="the other checkout's directory")
    p_startup.add_argument("--repeats", type=int, default=5, help="runs of each, alternated")
    p_vector = sub.add_parser(
        "vector", help="the Gymnasium vector env against SyncVectorEnv and AsyncVectorEnv"
    )
    p_vector.add_argument("--arena", default="obstacles")
    p_vector.add_argument("--copies", type=int, default=64, help="K copies of each variant")
    p_vector.add_argument(
        "--async-envs", type=int, default=None, help="single envs of AsyncVectorEnv (default K)"
    )
    p_vector.add_argument("--seconds", type=float, default=3.0, help="time per variant")
    args = parser.parse_args(argv)
    if args.bench == "startup":
        if args.repeats < 1:
            parser.error(f"--repeats must be >= 1, got {args.repeats}")
        from pipeline.bench import startup

        startup.main(args.baseline, args.repeats)
        return
    if args.bench == "study":
        from pipeline.bench import study

        study.main(args.dir, args.dvc_args, args.interval)
        return
    try:
        load_group("arena", args.arena)
    except ValueError as e:
        parser.error(str(e))
    if args.bench == "sim":
        ks = _ints(parser, "--ks", args.ks)
        sim.main(args.arena, ks, args.seconds, args.threads)
    elif args.bench == "scale":
        workers = _ints(parser, "--workers", args.workers)
        scale.main(args.arena, workers, args.copies, args.seconds, args.round_ticks)
    elif args.bench == "dqn":
        try:
            workers = [int(v) for v in args.workers.split(",")]
        except ValueError:
            workers = [-1]
        if min(workers) < 0:
            parser.error(f"--workers must be comma-separated integers >= 0, got {args.workers!r}")
        from pipeline.bench import dqn  # imports torch and TorchRL: only when asked for

        dqn.main(args.arena, workers, args.seconds)
    elif args.bench == "vector":
        async_envs = args.copies if args.async_envs is None else args.async_envs
        if min(args.copies, async_envs) < 1:
            parser.error(f"--copies and --async-envs must be >= 1, got {args.copies}, {async_envs}")
        from pipeline.bench import vector  # starts processes: only when asked for

        vector.main(args.arena, args.copies, async_envs, args.seconds)


if __name__ == "__main__":
    main()
