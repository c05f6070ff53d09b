"""Verdicts of the factors under the calibrated margins, their keys and their table.

A factor's verdict is :func:`~pipeline.skills.h2.verdict.decide` on its units, exactly as
the study's report judges the study's (criteria a-d, ``verdict`` of
``conf/verify.yaml``, the agent's calibrated margins), with the floor judged beside it.
Keys: ``h2_ablation/<factor>/<agent>/<rule>/...`` (:func:`~pipeline.report.h2.summary_keys`:
``verdict``, ``failed``, ``d_success`` with ``_lo``/``_hi``, ``d_return``, per arena).
"""

from collections.abc import Mapping, Sequence
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from pipeline.core.io import load_npz
from pipeline.core.paths import verify_dir
from pipeline.report.h2 import FLOOR, judge, read_verified, summary_keys
from pipeline.report.tables import fmt, markdown_table, read_json
from pipeline.skills.h2.verdict import Thresholds, Unit, Verdict, decide

#: A factor's verdicts: (agent, policy) -> the verdict and its per-unit rows.
Judged = dict[tuple[str, str], tuple[Verdict, list[dict[str, Any]]]]


def judge_verified(
    root: Path,
    arenas: Sequence[str],
    seeds: Sequence[int],
    agent: str,
    skill: str,
    rules: Sequence[str],
    th: Thresholds,
) -> Judged:
    """Every rule's verdict and the floor's, from the verify outputs under ``root``."""
    study = SimpleNamespace(arenas=list(arenas), seeds=list(seeds))
    verified = read_verified(study, root, agent, skill)
    return {
        (agent, rule): judge(verified, root, agent, skill, rule, th) for rule in (*rules, FLOOR)
    }


def study_unit(
    study: Path, arena: str, agent: str, skill: str, seed: int, policy: str
) -> dict[str, float]:
    """``a1``, ``t5`` of one policy and of the floor in the study's ``verify.json``."""
    m = read_json(verify_dir(arena, agent, skill, seed, study) / "verify.json")
    return {
        "a1": m[f"skill/{policy}/a1"],
        "t5": m[f"skill/{policy}/t5"],
        "a1_floor": m["skill/floor/a1"],
        "t5_floor": m["skill/floor/t5"],
    }


def measured_units(
    measured: Mapping[tuple[str, int], Mapping[str, np.ndarray]],
    one_step: Mapping[tuple[str, int], Mapping[str, float]],
    hold: int,
) -> list[Unit]:
    """Units from in-process measures of one agent x policy.

    ``measured[arena, seed]`` holds the per-start arrays ``success_<hold>``,
    ``return_<hold>``, ``success_pi_m`` and ``return_pi_m``; ``one_step`` the unchanged
    one-step figures (a1, t5 and the floor's) of the same policies.
    """
    return [
        Unit(
            arena,
            seed,
            d_success=m[f"success_{hold}"].astype(float) - m["success_pi_m"],
            d_return=m[f"return_{hold}"] - m["return_pi_m"],
            **one_step[arena, seed],
        )
        for (arena, seed), m in measured.items()
    ]


def factor_keys(factor: str, judged: Judged) -> dict[str, Any]:
    """``summary.json`` keys of one factor."""
    out: dict[str, Any] = {}
    for (agent, policy), (v, _) in judged.items():
        out.update(summary_keys(f"h2_ablation/{factor}/{agent}/{policy}", v))
    return out


def verdict_rows(factor: str, judged: Judged) -> list[dict[str, Any]]:
    """One row per agent x rule of a factor: verdict, the floor's, d success and return."""
    rows = []
    for (agent, policy), (v, _) in judged.items():
        if policy == FLOOR:
            continue
        floor = judged[agent, FLOOR][0]
        p = v.pooled
        rows.append(
            {
                "factor": factor,
                "agent": agent,
                "rule": policy,
                "verdict": v.verdict.upper(),
                "floor": floor.verdict.upper(),
                "failed": ", ".join(v.failed) or "–",
                "d success [90% CI]": f"{fmt(p['d_success'])} [{fmt(p['d_success_lo'])}, "
                f"{fmt(p['d_success_hi'])}]",
                "d return [90% CI]": f"{p['d_return']:.2f} [{p['d_return_lo']:.2f}, "
                f"{p['d_return_hi']:.2f}]",
                "worst unit": fmt(p["worst_unit_d_success"]),
                "units": f"{p['units']:.0f}",
            }
        )
    return rows


def unit_table(judged: Judged, extra: Mapping[tuple[str, str, str, int], str] | None = None) -> str:
    """Per agent x rule, one row per unit: arena, seed, d success, McNemar, failures."""
    parts = []
    for (agent, policy), (_, rows) in judged.items():
        if policy == FLOOR or not rows:
            continue
        shown = []
        for r in rows:
            row = {k: r[k] for k in ("arena", "seed", "d success") if k in r}
            for key in ("lost / won", "boundary / time-out"):
                if key in r:
                    row[key] = r[key]
            if extra is not None:
                row["time-outs by kind"] = extra.get((agent, policy, r["arena"], r["seed"]), "–")
            shown.append(row)
        parts.append(f"*{agent} / {policy}*\n\n" + markdown_table(shown, list(shown[0])))
    return "\n\n".join(parts)


def decide_units(units: list[Unit], th: Thresholds, agent: str) -> Verdict:
    """:func:`decide` with the agent's calibrated margins."""
    return decide(units, th, th.for_agent(agent))


def unit_rows(units: list[Unit]) -> list[dict[str, Any]]:
    """The per-unit rows of in-process units (arena, seed, d success)."""
    return [
        {"arena": u.arena, "seed": u.seed, "d success": float(u.d_success.mean())} for u in units
    ]


def arrays_of(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz`` artefact."""
    return load_npz(path)[1]
