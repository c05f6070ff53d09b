"""What a factor measures in this process, one unit (arena x agent x seed) at a time.

Every measure uses the paired starts of the study's own verify stage for that arena
(``h2.npz``'s ``starts``, the same for every seed), so its per-start differences pair
start by start with the study's:

* :func:`floor_unit`: the noise floor on calibration seeds (pi_M of ``seed`` outside the
  skill, of ``floor`` inside), the differences composite - pi_M;
* :func:`commit_unit`: the composite of one policy inside the skill as the study runs it
  (``hold`` 0) and with a committed handover (``hold`` ticks), with every episode's kind
  (:mod:`pipeline.skills.h2.handover`);
* :func:`distance_unit`: how far R' of one rule is from ``Q^{pi_M}`` at the exits pi_M'
  takes from pi_M's skill visits (:func:`~pipeline.skills.h2.measures.exit_errors`).

Each takes plain arguments and returns plain arrays, so a process pool runs them.
"""

from pathlib import Path
from typing import Any

import numpy as np
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig

from pipeline.arena.probe import FREE, discounted_rollouts, probe_rows
from pipeline.core.config import CONF_DIR
from pipeline.core.io import load_npz
from pipeline.runtime.schema import register
from pipeline.runtime.skill_inputs import arena_batch, load_pi_m, load_unit, skill_setup
from pipeline.skills.h2.checks import composite_policy
from pipeline.skills.h2.handover import handover_rollouts
from pipeline.skills.h2.measures import exit_errors
from pipeline.skills.rf import exit_rf


def unit_config(overrides: list[str]) -> DictConfig:
    """The verify stage's config of one unit (``overrides``: arena, agent, seed, dirs)."""
    register()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return compose("verify", overrides=["tracking=off", *overrides])


def study_starts(verify_dir: Path) -> np.ndarray:
    """The paired starts of a verify stage (``h2.npz``)."""
    return load_npz(verify_dir / "h2.npz")[1]["starts"]


def _rows(starts: np.ndarray) -> np.ndarray:
    return probe_rows(starts, np.zeros(len(starts)), np.full(len(starts), FREE))


def floor_unit(
    overrides: list[str], floor_dir: str, floor: int, starts: np.ndarray
) -> dict[str, np.ndarray]:
    """The floor's per-start ``d_success`` and ``d_return`` (pi_M of ``floor`` inside)."""
    cfg = unit_config(overrides)
    p = skill_setup(cfg)
    pi_m = load_pi_m(p, cfg, cfg.train_dir)
    ref = load_pi_m(p, cfg, floor_dir, seed=floor)
    batch = arena_batch(cfg)
    try:
        in_skill = exit_rf(pi_m, p.skill, p.states, p.n_actions).in_skill
        gamma, rows = p.config.gamma, _rows(starts)
        alone = discounted_rollouts(batch, pi_m.act, rows, gamma)
        mixed = discounted_rollouts(
            batch, composite_policy(in_skill, ref.act, pi_m.act), rows, gamma
        )
    finally:
        batch.close()
    return {
        "d_success": mixed.success.astype(float) - alone.success,
        "d_return": mixed.returns - alone.returns,
    }


def commit_unit(
    overrides: list[str], policy: str, starts: np.ndarray, hold: int, window: int
) -> dict[str, np.ndarray]:
    """The composite of ``policy`` (a rule, or ``floor``) with hold 0 and with ``hold``.

    Returns per start ``success_<h>``, ``return_<h>``, ``kind_<h>`` and ``crossings_<h>``
    for ``h`` in ``0`` and ``hold``, and pi_M's own ``success_pi_m``, ``return_pi_m``.
    """
    cfg = unit_config(overrides)
    p = skill_setup(cfg)
    u = load_unit(p, cfg)
    inside = u.floor if policy == "floor" else u.pi_skill[policy]
    batch = arena_batch(cfg)
    out: dict[str, np.ndarray] = {}
    try:
        in_skill = exit_rf(u.pi_m, p.skill, p.states, p.n_actions).in_skill
        gamma, rows = p.config.gamma, _rows(starts)
        alone = discounted_rollouts(batch, u.pi_m.act, rows, gamma)
        out.update(success_pi_m=alone.success, return_pi_m=alone.returns)
        for h in sorted({0, hold}):
            ran = handover_rollouts(batch, u.pi_m.act, inside.act, in_skill, rows, gamma, h, window)
            out.update(
                {
                    f"success_{h}": ran.success,
                    f"return_{h}": ran.returns,
                    f"kind_{h}": ran.kinds,
                    f"crossings_{h}": ran.crossings,
                }
            )
    finally:
        batch.close()
    return out


def distance_unit(overrides: list[str], rule: str, verify_dir: Path) -> dict[str, Any]:
    """R' of ``rule`` paid minus ``Q^{pi_M}`` at the exits pi_M' takes from pi_M's visits.

    The visits are those of the study's verify stage (``h2.npz``: up to ``h2.visits`` greedy
    skill visits of pi_M). Returns ``error`` (per exit) and ``rmse``.
    """
    cfg = unit_config(overrides)
    p = skill_setup(cfg)
    u = load_unit(p, cfg)
    h2 = load_npz(verify_dir / "h2.npz")[1]
    batch = arena_batch(cfg)
    try:
        learned = exit_rf(u.pi_m, p.skill, p.states, p.n_actions)
        paid_by, rule_of = u.exits(rule, learned)
        found = exit_errors(
            batch, paid_by, rule_of, u.pi_m.act, u.pi_skill[rule].act,
            h2["visit_pose"], h2["visit_t"], p.config.gamma,
        )  # fmt: skip
    finally:
        batch.close()
    error = found["exit_paid"] - found["exit_worth"]
    rmse = float(np.sqrt(np.mean(error**2))) if len(error) else float("nan")
    return {"error": error, "rmse": rmse}
