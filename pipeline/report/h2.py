"""The Hypothesis 2 verdict in the report: units from the verify stages, tables, readings.

For every skill agent x skill x exit rule of the study, the units (arena x seed) are read
from each verify stage's ``verify.json`` and ``h2.npz``
(:func:`~pipeline.skills.h2.measures.unit_measures`), judged by
:func:`~pipeline.skills.h2.verdict.decide`, and written as ``summary.json`` keys
(``h2/<agent>/<rule>/...``), a verdict table and a plain reading that explains every FAIL:
which criteria, whether the failure replicates over seeds, how the composite fails
(boundary exits or time-outs), what pi_M' earns in M' against pi_M, and the smallest
effect the design resolves.
"""

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from pipeline.arena.layout import load_layout
from pipeline.core.config import CONF_DIR, container, load_group
from pipeline.core.io import load_npz
from pipeline.core.paths import retrain_dir, verify_dir
from pipeline.mdp.rules import RULE_NAMES
from pipeline.report.tables import fmt, markdown_table, read_json
from pipeline.skills.figures import exit_figure, loss_figure
from pipeline.skills.h2.verdict import Margins, Thresholds, Unit, Verdict, decide

#: pi_M of another seed inside the skill: judged like a rule, it shows what the criteria
#: make of the learner's own noise.
FLOOR = "floor"
#: The per-arena figures of a verdict that ``summary.json`` keeps.
ARENA_KEYS = (
    "a1", "a1_floor", "t5", "t5_floor", "d_success", "d_success_lo", "d_success_hi",
    "d_return", "d_return_lo", "d_return_hi", "seeds",
)  # fmt: skip
WHAT = {
    "a": "the exact-model check of the M' construction (exit_value agreement below 1)",
    "b": "one-step agreement: pi_M' picks an action costing pi_M more than the floor does",
    "c": "large one-step losses (> loss_large) more often than the floor",
    "d": "the paired composite is not equivalent to pi_M in success or return",
}


#: Per (arena, seed): the verify stage's ``verify.json`` metrics and ``h2.npz`` arrays.
Verified = dict[tuple[str, int], tuple[dict[str, float], dict[str, np.ndarray]]]


def read_verified(study: Any, root: Path, agent: str, skill: str) -> Verified:
    """Every verify stage's outputs of one agent x skill over the study, each read once.

    Raises:
        ValueError: for a unit without its floor, or seeds of an arena measured on
            different paired starts (the verdict pairs them start by start).

    """
    out: Verified = {}
    for arena in study.arenas:
        first = None
        for seed in study.seeds:
            verify = verify_dir(arena, agent, skill, seed, root)
            m = read_json(verify / "verify.json")
            if "skill/floor/a1" not in m:
                raise ValueError(
                    f"{verify}/verify.json has no floor (skill/floor/*): run verify with "
                    "reference_train_dir and reference_seed (dvc repro verify)"
                )
            h2 = load_npz(verify / "h2.npz")[1]
            if first is None:
                first = h2["starts"]
            elif not np.array_equal(first, h2["starts"]):
                raise ValueError(
                    f"{verify}/h2.npz was measured on other paired starts than seed "
                    f"{study.seeds[0]} of {arena}: rerun verify with one eval.seed and h2.starts"
                )
            out[arena, seed] = m, h2
    return out


def unit_of(
    arena: str, seed: int, m: Mapping[str, float], h2: Mapping[str, np.ndarray], rule: str
) -> Unit:
    """The unit of ``rule`` from one verify stage's metrics ``m`` and arrays ``h2``."""
    exact = [m[k] for k in m if k.startswith("skill/exact/exit_value/agreement_")]
    return Unit(
        arena,
        seed,
        a1=m[f"skill/{rule}/a1"],
        a1_floor=m["skill/floor/a1"],
        t5=m[f"skill/{rule}/t5"],
        t5_floor=m["skill/floor/t5"],
        d_success=h2[f"success_{rule}"].astype(float) - h2["success_pi_m"],
        d_return=h2[f"return_{rule}"] - h2["return_pi_m"],
        exact=min(exact) if exact else None,
    )


def judge(
    verified: Verified, root: Path, agent: str, skill: str, rule: str, th: Thresholds
) -> tuple[Verdict, list[dict[str, Any]]]:  # the (d) margins: th.for_agent(agent)
    """The verdict of one agent x skill x rule and one row per unit (for the reading)."""
    units, rows = [], []
    for (arena, seed), (m, h2) in verified.items():
        unit = unit_of(arena, seed, m, h2, rule)
        units.append(unit)
        rows.append(
            {
                "arena": arena,
                "seed": seed,
                "a1": unit.a1,
                "a1 floor": unit.a1_floor,
                "t5": unit.t5,
                "t5 floor": unit.t5_floor,
                "d success": float(unit.d_success.mean()),
                "McNemar p": m[f"skill/{rule}/mcnemar_p"],
                "lost / won": f"{m[f'skill/{rule}/mcnemar_only_pi_m']:.0f} / "
                f"{m[f'skill/{rule}/mcnemar_only_composite']:.0f}",
                "boundary / time-out": f"{m[f'skill/{rule}/boundary_exits']:.0f} / "
                f"{m[f'skill/{rule}/timeouts']:.0f}",
                "M' return pi_M' / pi_M": m_prime(root, arena, agent, skill, rule, seed),
            }
        )
    return decide(units, th, th.for_agent(agent)), rows


def m_prime(root: Path, arena: str, agent: str, skill: str, rule: str, seed: int) -> str:
    """``"<pi_M' return in M'> / <pi_M's>"`` of the retrain stage (``–`` for the floor)."""
    if rule == FLOOR:
        return "–"
    m = read_json(retrain_dir(arena, agent, skill, rule, seed, root) / "metrics.json")
    return f"{m['retrain/mean_return']:.2f} / {m['retrain/pi_m_mean_return']:.2f}"


def summary_keys(prefix: str, v: Verdict) -> dict[str, Any]:
    """``summary.json`` entries of one verdict under ``prefix`` (``h2/<agent>/<rule>``)."""
    out: dict[str, Any] = {f"{prefix}/verdict": v.verdict, f"{prefix}/failed": v.failed}
    out.update({f"{prefix}/{k}": val for k, val in v.pooled.items() if not np.isnan(val)})
    for arena, row in v.arenas.items():
        out.update({f"{prefix}/{arena}/{k}": row[k] for k in ARENA_KEYS})
    return out


def verdict_table(verdicts: Mapping[str, Verdict], floors: Mapping[str, Verdict]) -> str:
    """One row per agent x rule: the verdict, the failed criteria and the pooled figures.

    ``floors[case]`` is the verdict of the case's noise floor (pi_M of another seed inside
    the skill, judged under the same margins), shown beside it.
    """
    rows = [
        {
            "case": case,
            "verdict": v.verdict.upper(),
            "floor": floors[case].verdict.upper(),
            "failed": ", ".join(v.failed) or "–",
            "IQM a1 - floor [95% CI]": f"{fmt(v.pooled['a1_gap_iqm'])} "
            f"[{fmt(v.pooled['a1_gap_iqm_lo'])}, {fmt(v.pooled['a1_gap_iqm_hi'])}]",
            "d success [90% CI]": f"{fmt(v.pooled['d_success'])} "
            f"[{fmt(v.pooled['d_success_lo'])}, {fmt(v.pooled['d_success_hi'])}]",
            "d return [90% CI]": f"{v.pooled['d_return']:.2f} "
            f"[{v.pooled['d_return_lo']:.2f}, {v.pooled['d_return_hi']:.2f}]",
            "units": f"{v.pooled['units']:.0f}",
        }
        for case, v in verdicts.items()
    ]
    columns = ["case", "verdict", "floor", "failed", "IQM a1 - floor [95% CI]"]
    columns.append("d success [90% CI]")
    return markdown_table(rows, [*columns, "d return [90% CI]", "units"])


def reading(
    case: str, v: Verdict, rows: Sequence[dict[str, Any]], th: Thresholds, margins: Margins
) -> str:
    """The plain reading of one verdict: what holds, and for a FAIL why."""
    half = (v.pooled["d_success_hi"] - v.pooled["d_success_lo"]) / 2
    lines = [
        f"**{case}: {v.verdict.upper()}.** With {v.pooled['units']:.0f} units the paired "
        f"success difference is resolved to +-{half:.3f} (half the 90 % CI; the calibrated "
        f"margins are +-{margins.success_margin} in success, +-{margins.return_margin} in "
        f"return, {margins.unit_loss} for one unit).",
    ]
    for criterion in v.failed:
        why = _replication(criterion, v, rows, th, margins)
        lines.append(f"- failed ({criterion}): {WHAT[criterion]}; {why}")
    lines += ["", markdown_table(rows, list(rows[0])) if rows else ""]
    return "\n".join(lines)


def _replication(
    criterion: str, v: Verdict, rows: Sequence[dict[str, Any]], th: Thresholds, margins: Margins
) -> str:
    if criterion == "b":
        bad = [r for r in rows if r["a1"] < th.a1_min or r["a1"] - r["a1 floor"] < th.a1_margin]
    elif criterion == "c":
        bad = [r for r in rows if r["t5"] > r["t5 floor"] + th.t5_margin]
    elif criterion == "d":
        bad = [r for r in rows if r["d success"] < -margins.success_margin]
        where = ", ".join(f"{r['arena']} seed {r['seed']}" for r in bad) or "no single unit"
        parts = equivalence_parts(v, margins)
        return f"{parts}; {len(bad)} of {len(rows)} units fail it on their own ({where})"
    else:
        return f"lowest exact agreement {fmt(v.pooled['exact_min'])}"
    where = ", ".join(f"{r['arena']} seed {r['seed']}" for r in bad) or "no single unit"
    return f"{len(bad)} of {len(rows)} units fail it on their own ({where})"


def equivalence_parts(v: Verdict, margins: Margins) -> str:
    """Which parts of (d) fail: the success CI, the return CI, the worst unit."""
    p, parts = v.pooled, []
    for name, margin in (("success", margins.success_margin), ("return", margins.return_margin)):
        lo, hi = p[f"d_{name}_lo"], p[f"d_{name}_hi"]
        if lo < -margin or hi > margin:
            parts.append(f"the {name} CI [{lo:.3f}, {hi:.3f}] is not within +-{margin}")
    if p["worst_unit_d_success"] < -margins.unit_loss:
        parts.append(f"a unit loses {-p['worst_unit_d_success']:.3f} > {margins.unit_loss}")
    return "; ".join(parts) or "within every margin"


def h2_by_arena(verified: Verified) -> dict[str, list[Mapping[str, np.ndarray]]]:
    """The ``h2.npz`` arrays of each arena's units (its seeds), in the study's order."""
    arenas: dict[str, list[Mapping[str, np.ndarray]]] = {}
    for (arena, _), (_, h2) in verified.items():
        arenas.setdefault(arena, []).append(h2)
    return arenas


def loss_visits(
    verified: Verified, policies: Sequence[str]
) -> dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """``{arena: {policy: (xy, loss)}}`` of pi_M's skill visits over the study's seeds."""
    arenas = h2_by_arena(verified)
    out = {}
    for arena, arrays in arenas.items():
        xy = np.concatenate([a["visit_pose"][:, :2] for a in arrays])
        out[arena] = {p: (xy, np.concatenate([a[f"loss_{p}"] for a in arrays])) for p in policies}
    return out


def exit_points(
    verified: Verified, rules: Sequence[str], large: float
) -> dict[str, dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """``{arena: {rule: (visit_xy, exit_xy, paid - worth)}}`` over the study's seeds.

    The visits are pi_M's skill visits where pi_M''s one-step loss exceeds ``large``; the
    exits those pi_M' reaches from them (:func:`~pipeline.skills.h2.measures.exit_errors`).
    """
    arenas = h2_by_arena(verified)
    out: dict[str, dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
    for arena, arrays in arenas.items():
        out[arena] = {}
        for rule in rules:
            visits = [a["visit_pose"][a[f"loss_{rule}"] > large, :2] for a in arrays]
            exits = [a[f"exit_pose_{rule}"][:, :2] for a in arrays]
            error = [a[f"exit_paid_{rule}"] - a[f"exit_worth_{rule}"] for a in arrays]
            out[arena][rule] = (
                np.concatenate(visits),
                np.concatenate(exits),
                np.concatenate(error),
            )
    return out


def exit_reading(case: str, points: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]]) -> str:
    """One line per rule: how far R' is off at the exits pi_M' steers to from large losses."""
    parts = []
    for arena, (_, _, error) in points.items():
        if len(error):
            parts.append(
                f"{arena}: {len(error)} exits, R' - value median {fmt(float(np.median(error)))}, "
                f"overpaid (> 1) {np.mean(error > 1):.0%}"
            )
        else:
            parts.append(f"{arena}: no exits")
    return f"**{case}**, R' where pi_M' loses most: " + "; ".join(parts) + "."


def case_name(agent: str, skill: str, rule: str, skills: Any) -> str:
    """``<agent>/<rule>`` (``<agent>/<skill>/<rule>`` when the study has several skills)."""
    return f"{agent}/{rule}" if len(skills) == 1 else f"{agent}/{skill}/{rule}"


def verdicts(cfg: DictConfig) -> tuple[dict[str, Any], str, dict[str, Any]]:
    """The Hypothesis 2 verdict of every skill agent x skill x rule.

    Returns the ``summary.json`` keys, the markdown and the figures of the large one-step
    losses (file name -> figure), all read before anything is written.
    """
    s, root = cfg.study, Path(cfg.artifacts)
    verify_cfg = OmegaConf.load(CONF_DIR / "verify.yaml")
    th = Thresholds(**container(verify_cfg.verdict))
    layouts = {a: load_layout(load_group("arena", a)) for a in s.arenas}
    judged, floors, readings, summary, figures = {}, {}, [], {}, {}
    for agent in s.skill_agents:
        margins = th.for_agent(agent)
        summary.update({f"h2/{agent}/margins/{k}": v for k, v in vars(margins).items()})
        for skill in s.skills:
            verified = read_verified(s, root, agent, skill)
            floor, _ = judge(verified, root, agent, skill, FLOOR, th)
            for rule in (*RULE_NAMES, FLOOR):
                case = case_name(agent, skill, rule, s.skills)
                v, rows = judge(verified, root, agent, skill, rule, th)
                judged[case], floors[case] = v, floor
                summary.update(summary_keys(f"h2/{case}", v))
                readings.append(reading(case, v, rows, th, margins))
            name = f"h2_losses_{agent}_{skill}.png"
            visits = loss_visits(verified, [*RULE_NAMES, FLOOR])
            large = float(verify_cfg.h2.loss_large)
            title = f"{agent} / {skill}: skill visits of pi_M (seeds {list(s.seeds)})"
            figures[name] = loss_figure(layouts, float(cfg.rf.k_min), visits, large, title)
            readings.append(f"![large one-step losses, {agent} / {skill}]({name})")
            points = exit_points(verified, RULE_NAMES, large)
            for rule in RULE_NAMES:
                case = case_name(agent, skill, rule, s.skills)
                readings.append(exit_reading(case, {a: p[rule] for a, p in points.items()}))
            name = f"h2_exits_{agent}_{skill}.png"
            title = f"{agent} / {skill}: where pi_M' leaves the skill from its large losses"
            figures[name] = exit_figure(layouts, float(cfg.rf.k_min), points, title)
            readings.append(f"![R' at the exits of large losses, {agent} / {skill}]({name})")
    text = "\n\n".join([verdict_table(judged, floors), *readings])
    return summary, text, figures
