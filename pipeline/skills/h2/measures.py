"""The measures of one Hypothesis 2 unit (arena x agent x seed) against the simulator.

Given pi_M, pi_M' per rule and the *floor* (pi_M of another training seed, used inside
the skill as pi_M' is), on the same starts:

* **one-step loss** on greedy skill visits of pi_M (:mod:`pipeline.skills.h2.oracle`):
  ``a1`` (share of visits where the policy's action costs pi_M at most ``loss_small``),
  ``t5`` (share costing more than ``loss_large``), the mean loss;
* **paired composite**: pi_M alone and the composite (the policy inside the skill, pi_M
  outside) from every start: success, discounted return, the McNemar test of the paired
  successes, and the failures split into boundary exits and time-outs;
* **R' at the exits** (:func:`exit_errors`): from the visits where pi_M' loses most, where
  pi_M' leaves the skill, what R' pays there and what that exit is worth to pi_M.

:func:`unit_measures` returns the metrics (``skill/<policy>/...``) and the per-start and
per-visit arrays that the verdict pools over seeds.
"""

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from pipeline.arena.episodes import ArenaBatch
from pipeline.arena.evaluate import Evaluation, Policy, evaluate
from pipeline.arena.probe import FREE, Probe, discounted_rollouts, probe_rows
from pipeline.core.stats import discordant, mcnemar_exact
from pipeline.mdp.rules import ExitRule
from pipeline.skills.env import SkillEnv
from pipeline.skills.experience import Experience, RecordingBatch, record_rollouts
from pipeline.skills.h2.checks import composite_policy
from pipeline.skills.h2.oracle import action_values, loss_shares, one_step_loss
from pipeline.skills.rf import ExitRF


@dataclass
class H2Settings:  # not frozen: it is also the schema of its config block
    """``h2`` of ``conf/verify.yaml``."""

    starts: int
    visits: int
    loss_small: float
    loss_large: float

    def __post_init__(self) -> None:
        if self.starts < 1 or self.visits < 1:
            raise ValueError("h2.starts and h2.visits must be >= 1")
        if not 0 <= self.loss_small <= self.loss_large:
            raise ValueError("h2.loss_small must be in [0, h2.loss_large]")


def run_pi_m(
    batch: ArenaBatch,
    pi_m: Policy,
    in_skill: Callable[[np.ndarray], np.ndarray],
    rows: np.ndarray,
    gamma: float,
    n: int,
    rng: np.random.Generator,
) -> tuple[Experience, Evaluation]:
    """pi_M from every probe row, once: up to ``n`` of its skill visits, and its outcomes.

    The returns of the evaluation are discounted (:class:`~pipeline.skills.h2.oracle.Probe`).
    """
    exp, alone = record_rollouts(Probe(batch, gamma), None, pi_m, rows)
    visits = exp.select(in_skill(exp.obs))
    pick = np.sort(rng.choice(len(visits), min(n, len(visits)), replace=False))
    return visits.select(pick), alone


def unit_measures(
    batch: ArenaBatch,
    pi_m: Policy,
    inside: Mapping[str, Policy],
    in_skill: Callable[[np.ndarray], np.ndarray],
    starts: np.ndarray,
    settings: H2Settings,
    gamma: float,
    rng: np.random.Generator,
) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Loss shares and paired composite of every policy in ``inside`` (name -> policy).

    ``starts`` (n, 3) are the paired evaluation starts; ``rng`` picks the visits.
    """
    rows = probe_rows(starts, np.zeros(len(starts)), np.full(len(starts), FREE))
    visits, alone = run_pi_m(batch, pi_m, in_skill, rows, gamma, settings.visits, rng)
    poses, t0, obs, reference = visits.pose, visits.t, visits.obs, visits.a
    q = action_values(batch, pi_m, poses, t0, batch.robot.n_actions, gamma)
    metrics = {
        "skill/h2/visits": float(len(poses)),
        "skill/h2/starts": float(len(starts)),
        "skill/h2/pi_m_success": float(alone.success.mean()),
        "skill/h2/pi_m_return": float(alone.returns.mean()),
    }
    arrays = {
        "visit_pose": poses,
        "visit_t": t0,
        "visit_q": q,
        "visit_pi_m": reference,
        "starts": starts,
        "success_pi_m": alone.success,
        "return_pi_m": alone.returns,
    }
    for name, policy in inside.items():
        chosen = policy(obs) if len(obs) else np.zeros(0, np.int64)
        loss = one_step_loss(q, reference, chosen)
        shares = loss_shares(loss, settings.loss_small, settings.loss_large)
        metrics.update({f"skill/{name}/{k}": v for k, v in shares.items()})
        ev = discounted_rollouts(batch, composite_policy(in_skill, policy, pi_m), rows, gamma)
        b, c = discordant(alone.success, ev.success)
        failed = ~ev.success
        metrics.update(
            {
                f"skill/{name}/paired_success": float(ev.success.mean()),
                f"skill/{name}/paired_return": float(ev.returns.mean()),
                f"skill/{name}/d_success": float(ev.success.mean() - alone.success.mean()),
                f"skill/{name}/d_return": float(ev.returns.mean() - alone.returns.mean()),
                f"skill/{name}/mcnemar_only_pi_m": float(b),
                f"skill/{name}/mcnemar_only_composite": float(c),
                f"skill/{name}/mcnemar_p": mcnemar_exact(b, c),
                f"skill/{name}/boundary_exits": float(np.sum(failed & (ev.returns < 0))),
                f"skill/{name}/timeouts": float(np.sum(failed & (ev.returns == 0))),
            }
        )
        arrays.update(
            {
                f"visit_{name}": chosen,
                f"loss_{name}": loss,
                f"success_{name}": ev.success,
                f"return_{name}": ev.returns,
            }
        )
    return metrics, arrays


def exit_errors(
    batch: ArenaBatch,
    exits: ExitRF,
    rule: ExitRule,
    pi_m: Policy,
    policy: Policy,
    poses: np.ndarray,
    t0: np.ndarray,
    gamma: float,
) -> dict[str, np.ndarray]:
    """Where ``policy`` leaves the skill from each visit, what R' pays, what the exit is worth.

    From each visit (pose, ``t0`` ticks into its episode) ``policy`` runs in M' (``rule``)
    until it leaves the skill; the R' it is paid there is set against
    ``Q^{pi_M}(exit pose, exit action)`` by rollout, the value R' stands for. Positive
    ``paid - value`` is an exit R' overpays. Visits that time out inside the skill (or whose
    pose no longer observes a skill state) have no exit. Returns ``exit_pose`` (m, 3),
    ``exit_paid`` and ``exit_worth`` (m,).
    """
    none = {"exit_pose": np.zeros((0, 3)), "exit_paid": np.zeros(0), "exit_worth": np.zeros(0)}
    if not len(poses):
        return none
    try:
        env = SkillEnv(batch, exits, rule, poses)
    except ValueError:  # no pose observes a skill state any more
        return none
    keep = env.skill_mask(poses)
    recorder = RecordingBatch(Probe(env, 1.0))  # gamma 1: the R' paid, undiscounted
    evaluate(recorder, policy, probe_rows(poses[keep], t0[keep], np.full(keep.sum(), FREE)), 0)
    left = recorder.experience()
    left = left.select(left.terminated)
    rows = probe_rows(left.pose, left.t, left.a)
    worth = discounted_rollouts(batch, pi_m, rows, gamma).returns
    return {"exit_pose": left.pose, "exit_paid": left.r, "exit_worth": worth}


def exit_metrics(name: str, found: Mapping[str, np.ndarray]) -> dict[str, float]:
    """``skill/<name>/large_loss_exits`` and the median and share > 1 of R' paid - worth."""
    error = found["exit_paid"] - found["exit_worth"]
    nan = float("nan")
    return {
        f"skill/{name}/large_loss_exits": float(len(error)),
        f"skill/{name}/exit_error_median": float(np.median(error)) if len(error) else nan,
        f"skill/{name}/exit_overpaid": float(np.mean(error > 1.0)) if len(error) else nan,
    }
