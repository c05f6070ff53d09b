"""``python -m pipeline.factors [KEY=VALUE ...]``: Hypothesis 2 factor by factor.

Reads ``conf/factors.yaml`` (``KEY=VALUE`` overrides it, e.g. ``factors=[commit]``,
``study_dir=...``), the study's artefacts (``study_dir``: the train, extract, retrain and
verify outputs of ``dvc repro``) and the verdict's thresholds and margins
(``conf/verify.yaml``). For each factor it runs the stage jobs it needs into
``out_dir/<factor>`` (:mod:`.jobs`), measures what is measured in this process
(:mod:`.measure`) and judges (:mod:`.judge`). Writes into ``report_dir``: ``summary.json``
(``h2_ablation/...`` keys and the ``factors`` list, merged with an earlier run's so
factors can run one at a time), ``<factor>.md`` per factor, ``factors.md`` (all of them,
the verdict table first) and ``factors.png``. The study's own verdict under the same margins
(``h2_ablation/study/...``) is always written. Missing study artefacts or bad settings are
refused in one line before any work.
"""

import json
import logging
import sys
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from pipeline.core.config import CONF_DIR, container
from pipeline.core.io import atomic_path, save_figure, save_json, save_npz
from pipeline.core.paths import retrain_dir, train_dir, verify_dir
from pipeline.core.stats import spearman_ci
from pipeline.factors import jobs
from pipeline.factors.figures import factors_figure
from pipeline.factors.judge import (
    Judged,
    arrays_of,
    decide_units,
    factor_keys,
    judge_verified,
    measured_units,
    study_unit,
    unit_rows,
    unit_table,
    verdict_rows,
)
from pipeline.factors.measure import commit_unit, distance_unit, floor_unit, study_starts
from pipeline.factors.settings import FACTORS, FactorsSettings, load_settings
from pipeline.report.h2 import FLOOR
from pipeline.report.tables import fmt, markdown_table, read_json
from pipeline.skills.h2.calibration import CalibrationSettings, derive_margins, floor_pairs
from pipeline.skills.h2.handover import kind_counts
from pipeline.skills.h2.verdict import Thresholds

log = logging.getLogger("pipeline.factors")
#: What a factor returns: its summary keys, its markdown and its verdict rows.
Outcome = tuple[dict[str, Any], str, list[dict[str, Any]]]


def pool(s: FactorsSettings) -> ProcessPoolExecutor:
    """``jobs`` worker processes (spawned: each builds its own PyBullet world)."""
    return ProcessPoolExecutor(max_workers=s.jobs, mp_context=get_context("spawn"))


#: One in-process measure: the function and its arguments.
Task = tuple[Callable[..., dict[str, Any]], tuple[Any, ...]]


def measure_all(s: FactorsSettings, factor: str, tasks: dict[tuple, Task]) -> dict[tuple, dict]:
    """Run every measure not kept yet (``jobs`` at a time) and keep it; return them all.

    Each result is kept as ``out_dir/<factor>/measures/<key>.npz``, so a second run (or one
    after a failure) only judges again. Delete the directory to measure again.
    """
    kept = Path(s.out_dir) / factor / "measures"
    path = {key: kept / ("-".join(map(str, key)) + ".npz") for key in tasks}
    todo = [key for key in tasks if not path[key].is_file()]
    if todo:
        log.info("%s: %d measures to run (%d kept)", factor, len(todo), len(tasks) - len(todo))
        with pool(s) as ex:
            futures = {key: ex.submit(tasks[key][0], *tasks[key][1]) for key in todo}
            for n, key in enumerate(todo, 1):
                result = futures[key].result()
                save_npz(
                    path[key],
                    {"key": list(map(str, key))},
                    **{k: np.asarray(v) for k, v in result.items()},
                )
                log.info("%s: measured %s (%d/%d)", factor, key, n, len(todo))
    return {key: arrays_of(path[key]) for key in tasks}


def same_root(root: Path) -> jobs.Where:
    """Every seed's artefacts under one root."""
    return lambda seed: root


def study_job(s: FactorsSettings, arena: str, agent: str, seed: int, rules: list[str]) -> jobs.Job:
    """The study's verify job of one unit (its arguments configure the in-process measures)."""
    study = same_root(s.study)
    (job,) = [
        j
        for j in jobs.verify_jobs(s, (study, study, s.study), s.study, agent, s.seeds, rules)
        if j.out_dir == verify_dir(arena, agent, s.skill, seed, s.study)
    ]
    return job


def check_study(s: FactorsSettings) -> None:
    """Refuse missing study artefacts before any work (one line, naming the fix)."""
    for arena in s.arenas:
        for agent in s.agents:
            for seed in s.seeds:
                path = verify_dir(arena, agent, s.skill, seed, s.study) / "h2.npz"
                if not path.is_file():
                    raise ValueError(
                        f"{path} is missing: run the study first (dvc repro) or set study_dir"
                    )


def baseline(s: FactorsSettings, th: Thresholds, calib: CalibrationSettings) -> Outcome:
    """The study's own verdicts under the calibrated margins (``h2_ablation/study``)."""
    judged: Judged = {}
    for agent in s.agents:
        judged.update(judge_verified(s.study, s.arenas, s.seeds, agent, s.skill, s.rules, th))
    text = "The study's pi_M' as the study trained them (the reference row of every factor).\n\n"
    return factor_keys("study", judged), text + unit_table(judged), verdict_rows("study", judged)


def calibrate(s: FactorsSettings, th: Thresholds, calib: CalibrationSettings) -> Outcome:
    """Train the calibration seeds, measure their floors, derive the margins."""
    waves = [
        [job for agent in s.agents for job in jobs.train_jobs(s, s.extra_seeds, agent, calib.seeds)]
    ]
    jobs.run_waves(waves, s.jobs, Path(s.out_dir) / "logs")
    keys: dict[str, Any] = {}
    rows = []
    tasks: dict[tuple, Task] = {}
    for agent in s.agents:
        for arena in s.arenas:
            starts = study_starts(verify_dir(arena, agent, s.skill, s.seeds[0], s.study))
            for seed, floor in floor_pairs(list(calib.seeds)):
                args = [f"arena={arena}", f"agent={agent}", f"seed={seed}"]
                args += [f"experiment={s.experiment}"]
                args.append(f"train_dir={train_dir(arena, agent, seed, s.extra_seeds)}")
                floor_dir = str(train_dir(arena, agent, floor, s.extra_seeds))
                tasks[agent, arena, seed, floor] = (floor_unit, (args, floor_dir, floor, starts))
    done = measure_all(s, "calibrate", tasks)
    for agent in s.agents:
        success = {
            a: np.stack([v["d_success"] for k, v in done.items() if k[:2] == (agent, a)])
            for a in s.arenas
        }
        returns = {
            a: np.stack([v["d_return"] for k, v in done.items() if k[:2] == (agent, a)])
            for a in s.arenas
        }
        margins, detail = derive_margins(success, returns, len(s.seeds), calib)
        configured = th.for_agent(agent)
        keys.update({f"h2_ablation/calibration/{agent}/{k}": v for k, v in vars(margins).items()})
        keys.update(
            {f"h2_ablation/calibration/{agent}/{k.split('/', 1)[1]}": v for k, v in detail.items()}
        )
        keys[f"h2_ablation/calibration/{agent}/configured"] = configured == margins
        rows.append(
            {
                "agent": agent,
                "floor units": f"{detail['calibration/units']:.0f}",
                "floor d success (mean)": fmt(detail["calibration/floor_d_success"]),
                "success margin": f"{margins.success_margin}",
                "return margin": f"{margins.return_margin}",
                "unit loss": f"{margins.unit_loss}",
                "in conf/verify.yaml": "yes"
                if configured == margins
                else f"no ({vars(configured)})",
            }
        )
    text = (
        f"Floor units: every ordered pair of the calibration seeds {list(calib.seeds)} in every "
        f"arena; {calib.studies} studies of {len(s.seeds)} seeds per arena resampled from them; "
        f"margins at their {calib.quantile:.0%} quantile (pipeline/skills/h2/calibration.py).\n\n"
    )
    return keys, text + markdown_table(rows, list(rows[0])), []


def commit(s: FactorsSettings, th: Thresholds, calib: CalibrationSettings) -> Outcome:
    """The study's policies with a committed handover; every failure's kind."""
    hold, window = s.commit.hold, s.commit.window
    tasks: dict[tuple, Task] = {}
    for agent in s.agents:
        for arena in s.arenas:
            for seed in s.seeds:
                job = study_job(s, arena, agent, seed, s.rules)
                starts = study_starts(job.out_dir)
                for policy in (*s.rules, FLOOR):
                    args = (list(job.args), policy, starts, hold, window)
                    tasks[agent, policy, arena, seed] = (commit_unit, args)
    done = measure_all(s, "commit", tasks)
    keys: dict[str, Any] = {}
    judged: Judged = {}
    kinds: dict[tuple[str, str, str, int], str] = {}
    for agent in s.agents:
        for policy in (*s.rules, FLOOR):
            measured = {
                (a, seed): v for (g, p, a, seed), v in done.items() if (g, p) == (agent, policy)
            }
            one_step = {
                (a, seed): study_unit(s.study, a, agent, s.skill, seed, policy)
                for (a, seed) in measured
            }
            units = measured_units(measured, one_step, hold)
            judged[agent, policy] = (decide_units(units, th, agent), unit_rows(units))
            for h in sorted({0, hold}):
                counts = kind_counts(np.concatenate([m[f"kind_{h}"] for m in measured.values()]))
                keys.update(
                    {
                        f"h2_ablation/commit/{agent}/{policy}/kinds_hold{h}/{k}": v
                        for k, v in counts.items()
                    }
                )
            diff = max(  # hold 0 is the study's composite: it replays the study's returns
                float(
                    np.max(
                        np.abs(m["return_0"] - study_arrays(s, a, agent, seed)[f"return_{policy}"])
                    )
                )
                for (a, seed), m in measured.items()
            )
            keys[f"h2_ablation/commit/{agent}/{policy}/hold0_max_return_diff"] = diff
            for (a, seed), m in measured.items():
                timeouts = [k for k in m[f"kind_{hold}"] if k not in ("success", "boundary")]
                before = [k for k in m["kind_0"] if k not in ("success", "boundary")]
                kinds[agent, policy, a, seed] = (
                    f"{_kinds(before)} -> {_kinds(timeouts)}" if before or timeouts else "–"
                )
    keys.update(factor_keys("commit", judged))
    text = (
        f"pi_M keeps control for {hold} ticks after pi_M' leaves the skill; time-outs by kind "
        f"(last {window} ticks: inside / outside / switching), per-step composite -> committed.\n\n"
    )
    return keys, text + unit_table(judged, kinds), verdict_rows("commit", judged)


def _kinds(kinds: list[str]) -> str:
    counts = {k: kinds.count(k) for k in ("inside", "outside", "switching")}
    return " / ".join(str(v) for v in counts.values())


def study_arrays(s: FactorsSettings, arena: str, agent: str, seed: int) -> dict[str, np.ndarray]:
    """The study's per-start and per-visit arrays of one unit (``h2.npz``)."""
    return arrays_of(verify_dir(arena, agent, s.skill, seed, s.study) / "h2.npz")


def stage_factor(
    factor: str,
    rules_of: Callable[[FactorsSettings], list[str]],
    waves_of: Callable[..., list[list[jobs.Job]]],
) -> Callable[[FactorsSettings, Thresholds, CalibrationSettings], Outcome]:
    """A factor made of stage jobs: run its waves, then judge its verify outputs."""

    def run(s: FactorsSettings, th: Thresholds, calib: CalibrationSettings) -> Outcome:
        root = s.root(factor)
        agents = agents_of(s, factor)
        jobs.run_waves(waves_of(s, root, agents), s.jobs, Path(s.out_dir) / "logs")
        judged: Judged = {}
        seeds = s.return_to_go.seeds if factor == "return_to_go" else s.seeds
        for agent in agents:
            judged.update(judge_verified(root, s.arenas, seeds, agent, s.skill, rules_of(s), th))
        return factor_keys(factor, judged), unit_table(judged), verdict_rows(factor, judged)

    return run


def agents_of(s: FactorsSettings, factor: str) -> list[str]:
    """The agents a factor changes (budget4 and resolution: those with overrides)."""
    if factor == "budget4":
        return [a for a in s.agents if a in s.budget4.overrides]
    if factor == "resolution":
        return [a for a in s.agents if a in s.resolution]
    return list(s.agents)


def oracle_waves(s: FactorsSettings, root: Path, agents: list[str]) -> list[list[jobs.Job]]:
    """oracle_rf: pi_M' retrained on the oracle R', then verified."""
    study = same_root(s.study)
    return [
        [j for a in agents for j in jobs.retrain_jobs(s, study, root, a, s.seeds, ["oracle"])],
        [
            j
            for a in agents
            for j in jobs.verify_jobs(s, (study, study, root), root, a, s.seeds, ["oracle"])
        ],
    ]


def budget_waves(s: FactorsSettings, root: Path, agents: list[str]) -> list[list[jobs.Job]]:
    """budget4: pi_M' retrained with the larger budget, then verified."""
    study, rules = same_root(s.study), list(s.budget4.rules)
    return [
        [
            j
            for a in agents
            for j in jobs.retrain_jobs(s, study, root, a, s.seeds, rules, s.budget4.overrides[a])
        ],
        [
            j
            for a in agents
            for j in jobs.verify_jobs(s, (study, study, root), root, a, s.seeds, rules)
        ],
    ]


def resolution_waves(s: FactorsSettings, root: Path, agents: list[str]) -> list[list[jobs.Job]]:
    """resolution: the whole chain on the finer discretisation."""
    here = same_root(root)
    return [
        [j for a in agents for j in jobs.train_jobs(s, root, a, s.seeds, s.resolution[a])],
        [j for a in agents for j in jobs.extract_jobs(s, here, root, a, s.seeds, s.resolution[a])],
        [
            j
            for a in agents
            for j in jobs.retrain_jobs(s, here, root, a, s.seeds, s.rules, s.resolution[a])
        ],
        [
            j
            for a in agents
            for j in jobs.verify_jobs(
                s, (here, here, root), root, a, s.seeds, s.rules, s.resolution[a]
            )
        ],
    ]


def return_to_go_waves(s: FactorsSettings, root: Path, agents: list[str]) -> list[list[jobs.Job]]:
    """return_to_go: the extra seeds trained and extracted, every seed retrained and verified."""
    seeds = list(s.return_to_go.seeds)
    new = [seed for seed in seeds if seed not in s.seeds]

    def trained(seed: int) -> Path:
        return s.study if seed in s.seeds else s.extra_seeds

    def extracted(seed: int) -> Path:
        return s.study if seed in s.seeds else root

    rule = ["return_to_go"]
    return [
        [j for a in agents for j in jobs.train_jobs(s, s.extra_seeds, a, new)],
        [j for a in agents for j in jobs.extract_jobs(s, trained, root, a, new)],
        [j for a in agents for j in jobs.retrain_jobs(s, extracted, root, a, seeds, rule)],
        [
            j
            for a in agents
            for j in jobs.verify_jobs(s, (trained, extracted, root), root, a, seeds, rule)
        ],
    ]


#: The factor whose retrain stage trained a table rule's pi_M' on the study's seeds.
TABLE_FACTOR = {"return_to_go": "return_to_go", "oracle": "oracle_rf"}


def rule_root(s: FactorsSettings, rule: str) -> Path:
    """Where a rule's pi_M' of the study's seeds were trained: the study, or its factor's."""
    return s.root(TABLE_FACTOR[rule]) if rule in TABLE_FACTOR else s.study


def distance_args(s: FactorsSettings, arena: str, agent: str, seed: int, rule: str) -> list[str]:
    """The unit's verify configuration with ``rule``'s pi_M' as its only retrain dir."""
    job = study_job(s, arena, agent, seed, s.rules)
    where = retrain_dir(arena, agent, s.skill, rule, seed, rule_root(s, rule))
    args = [a for a in job.args if "retrain_dirs" not in a]
    return [*args, "~retrain_dirs", f"+retrain_dirs={{{rule}: '{where}'}}"]


def distance(s: FactorsSettings, th: Thresholds, calib: CalibrationSettings) -> Outcome:
    """Per unit and rule: R' - Q^{pi_M} at pi_M''s exits; Spearman with the success loss."""
    units = [
        (agent, rule, arena, seed)
        for agent in s.agents
        for arena in s.arenas
        for seed in s.seeds
        for rule in s.distance.rules
    ]
    tasks: dict[tuple, Task] = {
        (g, r, a, seed): (
            distance_unit,
            (distance_args(s, a, g, seed, r), r, verify_dir(a, g, s.skill, seed, s.study)),
        )
        for g, r, a, seed in units
    }
    done = measure_all(s, "distance", tasks)
    keys: dict[str, Any] = {}
    rows, rmse, loss = [], [], []
    for (agent, rule, arena, seed), m in done.items():
        verified = verify_dir(arena, agent, s.skill, seed, rule_root(s, rule)) / "verify.json"
        d = read_json(verified)[f"skill/{rule}/d_success"]
        m = {"error": m["error"], "rmse": float(m["rmse"])}
        keys[f"h2_ablation/distance/{agent}/{rule}/{arena}/seed{seed}/rmse"] = m["rmse"]
        rows.append(
            {
                "agent": agent,
                "rule": rule,
                "arena": arena,
                "seed": seed,
                "exits": len(m["error"]),
                "RMSE R' - Q^pi_M": fmt(m["rmse"]),
                "d success": fmt(d),
            }
        )
        if np.isfinite(m["rmse"]):
            rmse.append(m["rmse"])
            loss.append(-d)
    rng = np.random.default_rng(s.distance.seed)
    rho, lo, hi = spearman_ci(np.array(rmse), np.array(loss), rng, s.distance.replicates, 0.95)
    spearman = {"spearman": rho, "spearman_lo": lo, "spearman_hi": hi, "units": float(len(rmse))}
    keys.update({f"h2_ablation/distance/{k}": v for k, v in spearman.items()})
    text = (
        "Reward distance: per unit, the RMSE over the exits pi_M' takes from pi_M's skill visits "
        "of R' paid minus Q^{pi_M}(exit pose, exit action) by rollout (the oracle, per "
        f"transition). Spearman of RMSE vs success loss over {len(rmse)} units: {rho:.2f} "
        f"[95% CI {lo:.2f}, {hi:.2f}].\n\n"
    )
    return keys, text + markdown_table(rows, list(rows[0])), []


RUNNERS: dict[str, Callable[[FactorsSettings, Thresholds, CalibrationSettings], Outcome]] = {
    "calibrate": calibrate,
    "commit": commit,
    "oracle_rf": stage_factor("oracle_rf", lambda s: ["oracle"], oracle_waves),
    "budget4": stage_factor("budget4", lambda s: list(s.budget4.rules), budget_waves),
    "resolution": stage_factor("resolution", lambda s: list(s.rules), resolution_waves),
    "return_to_go": stage_factor("return_to_go", lambda s: ["return_to_go"], return_to_go_waves),
    "distance": distance,
}


def write_report(
    report: Path, summary: dict[str, Any], sections: dict[str, str], rows: list[dict[str, Any]]
) -> None:
    """``summary.json``, ``factors.md`` (table, then each factor's section), ``factors.png``."""
    save_json(report / "summary.json", summary)
    order = ["study", *[f for f in FACTORS if f in sections]]
    table = markdown_table(rows, list(rows[0])) if rows else ""
    body = [f"## {name}\n\n{sections[name]}" for name in order if name in sections]
    with atomic_path(report / "factors.md") as tmp:
        tmp.write_text("\n\n".join(["# Hypothesis 2, factor by factor", table, *body]) + "\n")
    if rows:
        save_figure(report / "factors.png", factors_figure(rows, summary))


def main(argv: list[str] | None = None) -> None:
    """The command (module docstring)."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    args = sys.argv[1:] if argv is None else argv
    if any(a in ("-h", "--help") for a in args):
        print(__doc__)
        return
    try:
        s = load_settings(overrides=args)
        check_study(s)
        verify_cfg = OmegaConf.load(CONF_DIR / "verify.yaml")
        th = Thresholds(**container(verify_cfg.verdict))
        calib = CalibrationSettings(**container(verify_cfg.calibration))
        for agent in s.agents:
            th.for_agent(agent)
    except (ValueError, KeyError) as e:
        sys.exit(f"error: {e}")
    report = Path(s.report_dir)
    summary = (
        json.loads((report / "summary.json").read_text())
        if (report / "summary.json").is_file()
        else {}
    )
    sections = {p.stem: p.read_text() for p in report.glob("*.md") if p.stem in (*FACTORS, "study")}
    rows_path = report / "rows.json"
    rows = json.loads(rows_path.read_text()) if rows_path.is_file() else []
    try:
        for name in ["study", *s.factors]:
            log.info("factor %s", name)
            keys, text, new_rows = (baseline if name == "study" else RUNNERS[name])(s, th, calib)
            summary.update(keys)
            summary["factors"] = [
                f for f in ["study", *FACTORS] if f == name or f in summary.get("factors", [])
            ]
            rows = [r for r in rows if r["factor"] != name] + new_rows
            sections[name] = text
            with atomic_path(report / f"{name}.md") as tmp:
                tmp.write_text(text)
            save_json(rows_path, rows)
            write_report(report, summary, sections, rows)
    except (ValueError, RuntimeError, FileNotFoundError) as e:
        sys.exit(f"error: {e}")
    log.info("-> %s", report / "factors.md")
