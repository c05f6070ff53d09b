"""Report a finished optimal-environment search: ``python -m pipeline.stages.design_report``.

``python -m pipeline.stages.design_report SWEEP_DIR [--seeds 1 2 3] [--suite NAME]
[--compare ARENA ...]`` writes what :mod:`pipeline.design.report` describes (the best
layout as a ``conf/arena`` file, the study's plots, ``design_report.md``); a search
(``-m``) writes it by itself at its end (the ``DesignReport`` callback of
``conf/design.yaml``).
"""

import argparse
import logging
from collections.abc import Sequence
from pathlib import Path

from omegaconf import OmegaConf

from pipeline.core.config import load_group
from pipeline.design.report import CONFIG, report


def main(argv: Sequence[str] | None = None) -> None:
    """Report a finished search from its sweep directory."""
    ap = argparse.ArgumentParser(
        prog="python -m pipeline.stages.design_report", description=main.__doc__
    )
    ap.add_argument("sweep_dir", type=Path, help="the search's hydra.sweep.dir")
    ap.add_argument("--seeds", type=int, nargs="+", help="training seeds of the comparison")
    ap.add_argument("--suite", help="a conf/suite name to compare on (default: the search's)")
    ap.add_argument("--compare", nargs="+", help="conf/arena names (default: the search's)")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[%(asctime)s][%(name)s] %(message)s")
    saved = args.sweep_dir / CONFIG
    if not saved.is_file():
        raise SystemExit(f"error: {saved} not found: give the sweep directory of a design search")
    task = OmegaConf.load(saved)
    if args.compare:
        task.compare = args.compare
    try:
        suite_cfg = load_group("suite", args.suite) if args.suite else None
        report(args.sweep_dir, task, seeds=args.seeds, suite_cfg=suite_cfg)
    except ValueError as e:
        raise SystemExit(f"error: {e}") from None


if __name__ == "__main__":
    main()
