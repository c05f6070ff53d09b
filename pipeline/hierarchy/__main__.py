"""``python -m pipeline.hierarchy [all|run LEARNER|report] [KEY=VALUE ...]``: skills as options.

Reads ``conf/hierarchy.yaml`` (at its ``size``; ``KEY=VALUE`` overrides it, e.g.
``size=smoke``, ``seeds=[0,1]``, ``study_dir=...``) and the study's train and retrain
artefacts (``study_dir``):

* ``all`` (the default): every learner's runs and the zero-shot runs, then the report;
* ``run LEARNER``: one learner's runs (or ``zero_shot``), every seed learned, then scored on
  the held-out suite (``jobs`` at a time, each its own process, skipped when its directory
  holds its outputs already): a stage of ``hierarchy/dvc.yaml``;
* ``report``: summarises the runs finished so far into ``report_dir``: ``summary.json``
  (``hierarchy/<arena>/...`` keys), ``hierarchy.md`` (the table), ``curves.png`` and
  ``choices.png`` (which choice the greedy high level of seed 0 makes where);
* ``learn`` and ``score`` run one job (what the commands above start).

Missing study artefacts or bad settings are refused in one line before any work.
"""

import logging
import sys
import time
from pathlib import Path

from pipeline.core.io import load_npz, save_figure, save_json, save_text
from pipeline.factors.jobs import run_waves
from pipeline.hierarchy.inputs import check_study
from pipeline.hierarchy.settings import (
    LEARNERS,
    ZERO_SHOT,
    HierarchySettings,
    load_settings,
    study_policies,
)

#: The sub-commands (none: ``all``, every learner and the zero-shot runs, then the report).
COMMANDS = ("all", "run", "report", "learn", "score")

log = logging.getLogger("pipeline.hierarchy")


def _split(argv: list[str], keys: tuple[str, ...]) -> tuple[dict[str, str], list[str]]:
    own = {k: v for k, _, v in (a.partition("=") for a in argv) if k in keys}
    rest = [a for a in argv if a.partition("=")[0] not in keys]
    return own, rest


def settings_or_exit(overrides: list[str], names: list[str] | None = None) -> HierarchySettings:
    """The settings, checked with the study's artefacts; one line and exit 2 when refused.

    The artefacts checked are those the runs of ``names`` read (None: every learner's and
    the zero-shot runs').
    """
    try:
        s = load_settings(overrides=overrides)
        check_study(s, study_policies([*s.learners, ZERO_SHOT] if names is None else names))
    except (ValueError, FileNotFoundError) as e:
        sys.exit(f"error: {e}")
    except Exception as e:  # OmegaConf: an unknown key or a value of the wrong type
        sys.exit(f"error: {type(e).__name__}: {str(e).splitlines()[0]}")
    return s


def job(kind: str, argv: list[str]) -> None:
    """One ``learn`` or ``score`` job (``learner=``, ``seed=``, ``out_dir=`` the run's)."""
    from pipeline.hierarchy.runs import learn_run, score_run

    own, rest = _split(argv, ("learner", "seed", "out_dir"))
    s = settings_or_exit(rest, [own["learner"]])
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
    """The whole measurement, one learner's runs (``run``), the report, or one job."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    named = bool(argv) and argv[0] in COMMANDS
    command, argv = (argv[0], argv[1:]) if named else ("all", argv)
    if command in ("learn", "score"):
        job(command, argv)
        return
    names: list[str] = []
    if command == "run":
        known = ", ".join([*LEARNERS, ZERO_SHOT])
        if not argv or argv[0] not in (*LEARNERS, ZERO_SHOT):
            a_name = bool(argv) and "=" not in argv[0]  # KEY=VALUE is an override
            given = f"unknown learner {argv[0]!r}" if a_name else "no learner given"
            sys.exit(f"error: run LEARNER: {given}; learners are {known}")
        names, argv = [argv[0]], argv[1:]
    s = settings_or_exit(argv, names or None)
    if command == "all":
        names = [*s.learners, ZERO_SHOT]
    if names:
        from pipeline.hierarchy.runs import plan

        t0 = time.monotonic()
        run_waves(plan(s, argv, names), s.jobs, Path(s.logs))
        log.info("%s: %.0f s", ", ".join(names), time.monotonic() - t0)
    if command in ("all", "report"):
        report(s)


def report(s: HierarchySettings) -> None:
    """Summarise the finished runs into ``report_dir`` and print the table."""
    from pipeline.hierarchy.report import summarise, table

    summary, runs = summarise(s)
    out = Path(s.report_dir)
    save_json(out / "summary.json", summary)
    save_text(out / "hierarchy.md", table(s, summary) + "\n")
    figures(s, runs)
    print(table(s, summary))
    key = f"hierarchy/{s.arena}/speedup"
    if key in summary:
        lo, hi = summary[key + "_lo"], summary[key + "_hi"]
        print(f"speed-up flat_qlearning / options, steps to {s.threshold}: ", end="")
        print(f"{summary[key]:.2f} [{lo:.2f}, {hi:.2f}]")
    print(f"wrote {out}/summary.json, hierarchy.md, curves.png, choices.png")


if __name__ == "__main__":
    main(sys.argv[1:])
