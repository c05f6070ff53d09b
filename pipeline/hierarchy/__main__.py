"""``python -m pipeline.hierarchy [KEY=VALUE ...]``: skills as options, against flat learners.

Reads ``conf/hierarchy.yaml`` (``KEY=VALUE`` overrides it, e.g. ``seeds=[0,1]``,
``study_dir=...``) and the study's train and retrain artefacts (``study_dir``). Runs every
learner and seed (:mod:`.runs`; ``jobs`` at a time, each its own process, skipped when its
directory holds its outputs already), scores them on the held-out suite, and writes into
``report_dir``: ``summary.json`` (``hierarchy/<arena>/...`` keys), ``hierarchy.md`` (the
table), ``curves.png`` and ``choices.png`` (which choice the greedy high level of seed 0
makes where). Missing study artefacts or bad settings are refused in one line before any
work. ``learn`` and ``score`` run one job (what the command starts); ``report`` only
summarises the runs finished so far.
"""

import logging
import sys
import time
from pathlib import Path

from pipeline.core.io import load_npz, save_figure, save_json, save_text
from pipeline.factors.jobs import run_waves
from pipeline.hierarchy.inputs import check_study
from pipeline.hierarchy.settings import LEARNERS, HierarchySettings, load_settings

log = logging.getLogger("pipeline.hierarchy")


def _split(argv: list[str], keys: tuple[str, ...]) -> tuple[dict[str, str], list[str]]:
    own = {k: v for k, _, v in (a.partition("=") for a in argv) if k in keys}
    rest = [a for a in argv if a.partition("=")[0] not in keys]
    return own, rest


def settings_or_exit(overrides: list[str]) -> HierarchySettings:
    """The settings, checked with the study's artefacts; one line and exit 2 when refused."""
    try:
        s = load_settings(overrides=overrides)
        check_study(s, {LEARNERS[n][1] for n in s.learners if LEARNERS[n][0] is not None})
    except (ValueError, FileNotFoundError) as e:
        sys.exit(f"error: {e}")
    except Exception as e:  # OmegaConf: an unknown key or a value of the wrong type
        sys.exit(f"error: {type(e).__name__}: {str(e).splitlines()[0]}")
    return s


def job(kind: str, argv: list[str]) -> None:
    """One ``learn`` or ``score`` job (``learner=``, ``seed=``, ``out_dir=`` the run's)."""
    from pipeline.hierarchy.runs import learn_run, score_run

    own, rest = _split(argv, ("learner", "seed", "out_dir"))
    s = settings_or_exit(rest)
    out = Path(own["out_dir"])
    out.mkdir(parents=True, exist_ok=True)
    (learn_run if kind == "learn" else score_run)(s, own["learner"], int(own["seed"]), out)


def figures(s: HierarchySettings, runs: dict) -> None:
    """``curves.png`` and the choice map of the ``options`` learner of the first seed."""
    from pipeline.arena.episodes import make_arena_batch
    from pipeline.hierarchy.figures import choice_map, choice_map_figure, curves_figure
    from pipeline.hierarchy.runs import high_level

    report = Path(s.report_dir)
    curves = {name: [(r.steps, r.success) for r in rs] for name, rs in runs.items() if rs}
    title = f"{s.arena}: greedy success, {len(s.seeds)} seeds (thin) and their mean"
    save_figure(report / "curves.png", curves_figure(curves, s.threshold, title))
    if not runs.get("options"):
        return
    seed = s.seeds[0]
    _, data = load_npz(s.run_dir("options", seed) / "q_high.npz")
    policy = high_level(s, "options", seed, data["q"])
    batch = make_arena_batch(s.arena, num_threads=1)
    try:
        xy, share = choice_map(batch, policy.q, policy.avail, policy.disc, 0.1)
        names = [o.name for o in policy.options]
        fig = choice_map_figure(
            batch, xy, share, names, f"{s.arena}: greedy choice of options, seed {seed}"
        )
        save_figure(report / "choices.png", fig)
    finally:
        batch.close()


def main(argv: list[str]) -> None:
    """The whole measurement, or one job (``learn`` / ``score``)."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    if argv and argv[0] in ("learn", "score"):
        job(argv[0], argv[1:])
        return
    report_only = bool(argv) and argv[0] == "report"
    argv = argv[1:] if report_only else argv
    s = settings_or_exit(argv)
    from pipeline.hierarchy.report import summarise, table
    from pipeline.hierarchy.runs import plan

    t0 = time.monotonic()
    if not report_only:
        run_waves(plan(s, argv), s.jobs, Path(s.out_dir) / "logs")
    wall = time.monotonic() - t0
    summary, runs = summarise(s)
    if not report_only:
        summary[f"hierarchy/{s.arena}/wall_s"] = wall
    report = Path(s.report_dir)
    save_json(report / "summary.json", summary)
    save_text(report / "hierarchy.md", table(s, summary) + "\n")
    figures(s, runs)
    print(table(s, summary))
    key = f"hierarchy/{s.arena}/speedup"
    if key in summary:
        lo, hi = summary[key + "_lo"], summary[key + "_hi"]
        print(f"speed-up flat_qlearning / options, steps to {s.threshold}: ", end="")
        print(f"{summary[key]:.2f} [{lo:.2f}, {hi:.2f}]")
    print(f"wall {wall:.0f} s; wrote {report}/summary.json, hierarchy.md, curves.png, choices.png")


if __name__ == "__main__":
    main(sys.argv[1:])
