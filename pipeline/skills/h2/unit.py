"""One Hypothesis 2 unit (an arena x skill x seed): every ``skill/*`` metric, and ``verify.md``.

:func:`unit_metrics` measures pi_M, pi_M' of each rule and the noise floor (pi_M of another
seed) in the arena of M; :func:`markdown` is the unit's table.

Metrics (``skill/`` namespace; ``<rule>`` is ``paper`` or ``exit_value``):

* ``skill/<rule>/agreement_uniform``, ``skill/<rule>/agreement_visited``: greedy actions of
  pi_M' vs pi_M over the skill states of pi_M's experience, each once / weighted by greedy
  pi_M's visits on the evaluation starts;
* ``skill/<rule>/composite_success``: success in M of pi_M' inside the skill and pi_M
  outside, beside ``skill/pi_m_success``, on the same ``eval.episodes`` starts;
* ``skill/exact/<rule>/agreement_*``: the same agreements between the optimal policies of
  the model of M estimated from the experience and of its M';
  ``skill/exact/<rule>/learned_q_agreement_*``: pi_M vs the optimal policy of the model's M'
  built from the learned Q_M; ``skill/exact/learned_vs_model_agreement_*``: pi_M vs the
  model's optimal policy; ``skill/exact/bellman_residual`` and ``skill/exact/q_gap``: how far
  Q_M is from solving the model; ``skill/exact/stochastic_pairs`` (share of observed
  ``(s, a)`` with more than one successor), ``skill/exact/stochastic_transitions`` and
  ``skill/exact/mixed_exit_pairs`` (skill pairs that both stay and leave);
* ``skill/baseline/agreement_*`` (with ``reference_train_dir``, ``reference_seed``): pi_M vs
  the pi_M of another training seed, the agreement that relearning M itself reaches;
* against the simulator (:func:`~pipeline.skills.h2.measures.unit_measures`, settings ``h2``), per
  policy (each rule, and ``floor``: the reference pi_M inside the skill):
  ``skill/<policy>/{a1,t5,mean_loss}`` (one-step losses on pi_M's skill visits) and the
  paired composite ``skill/<policy>/{paired_success,paired_return,d_success,d_return,
  mcnemar_*,boundary_exits,timeouts}``; ``skill/h2/*`` pi_M's own. Per start and per visit
  in ``h2.npz``;
* R' where pi_M' loses most (:func:`~pipeline.skills.h2.measures.exit_errors`): from each visit
  with a one-step loss above ``h2.loss_large``, pi_M' runs in M' to its exit;
  ``skill/<rule>/{large_loss_exits,exit_error_median,exit_overpaid}`` (R' paid there minus
  the exit's value to pi_M by rollout: median, share above 1); the exits in ``h2.npz``
  (``exit_pose_<rule>``, ``exit_paid_<rule>``, ``exit_worth_<rule>``).

"""

import math
from dataclasses import dataclass, field

import numpy as np

from pipeline.agents.base import QFunction
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import ArenaBatch
from pipeline.arena.evaluate import evaluate
from pipeline.mdp.rules import PAPER, RULE_NAMES, ExitRule, exit_rule
from pipeline.skills.experience import Experience, record_rollouts
from pipeline.skills.h2.checks import composite_policy, learned_agreement, model_check
from pipeline.skills.h2.measures import H2Settings, exit_errors, exit_metrics, unit_measures
from pipeline.skills.predicate import Skill
from pipeline.skills.rf import ExitRF, exit_rf
from pipeline.skills.tables import TABLE_RULES


@dataclass(frozen=True, eq=False)
class UnitPolicies:
    """What one unit judges: pi_M, its experience, pi_M' per rule, and the floor.

    Attributes:
        pi_m: pi_M (the train stage's model).
        exp: pi_M's epsilon-greedy experience (the extract stage's ``experience.npz``).
        pi_skill: pi_M' of each exit rule (the retrain stage's models).
        floor: pi_M of another training seed (the noise floor), or None.
        tables: R' of each table rule among them (:mod:`pipeline.skills.tables`), paid
            as ``paper`` pays (``Q(o, a)`` of the exit pair).

    """

    pi_m: QFunction
    exp: Experience
    pi_skill: dict[str, QFunction]
    floor: QFunction | None
    tables: dict[str, ExitRF] = field(default_factory=dict)

    def exits(self, rule: str, learned: ExitRF) -> tuple[ExitRF, ExitRule]:
        """The R' pi_M' of ``rule`` was trained on, and the rule that pays it."""
        if rule in self.tables:
            return self.tables[rule], PAPER
        return learned, exit_rule(rule)


def unit_metrics(
    batch: ArenaBatch,
    skill: Skill,
    states: Discretiser | None,
    policies: UnitPolicies,
    settings: H2Settings,
    gamma: float,
    evaluation: tuple[int, int],
) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Every ``skill/*`` metric of one arena x skill x seed, in ``batch`` (the arena of M).

    ``gamma`` is the discount of M; ``evaluation`` is ``(seed, episodes)`` of the fixed
    evaluation starts. Also returns the per-start and per-visit arrays of the Hypothesis 2
    measures (:func:`~pipeline.skills.h2.measures.unit_measures`; ``h2.npz``).
    """
    pi_m, exp, pi_skill, ref = policies.pi_m, policies.exp, policies.pi_skill, policies.floor
    exits = exit_rf(pi_m, skill, states, batch.robot.n_actions)
    in_skill = exits.in_skill
    rng = np.random.default_rng(evaluation[0])
    starts = batch.sample_starts(rng, int(evaluation[1]))
    greedy_exp, greedy_ev = record_rollouts(batch, states, pi_m.act, starts)
    composite = {
        rule: evaluate(batch, composite_policy(in_skill, pi.act, pi_m.act), starts, record=0)
        for rule, pi in pi_skill.items()
    }
    inside = {rule: pi.act for rule, pi in pi_skill.items()}
    if ref is not None:
        inside["floor"] = ref.act
    h2, arrays = unit_measures(
        batch,
        pi_m.act,
        inside,
        in_skill,
        batch.sample_starts(rng, settings.starts),
        settings,
        gamma,
        rng,
    )
    for rule, pi in pi_skill.items():
        large = arrays[f"loss_{rule}"] > settings.loss_large
        paid_by, rule_of = policies.exits(rule, exits)
        found = exit_errors(
            batch, paid_by, rule_of, pi_m.act, pi.act,
            arrays["visit_pose"][large], arrays["visit_t"][large], gamma,
        )  # fmt: skip
        arrays.update({f"{key}_{rule}": v for key, v in found.items()})
        h2.update(exit_metrics(rule, found))
    uniform, visits = (e.select(in_skill(e.obs)) for e in (exp, greedy_exp))
    metrics = {
        "skill/pi_m_success": float(greedy_ev.success.mean()),
        "skill/pi_m_visit_fraction": float(len(visits) / max(len(greedy_exp), 1)),
        "skill/experience_steps": float(len(exp)),
    }
    if states is None:
        metrics["skill/observations"] = float(len(uniform))
    else:
        metrics["skill/states"] = float(len(np.unique(uniform.s)))
    for rule, pi in pi_skill.items():
        for key, value in learned_agreement(pi_m, pi, uniform, visits).items():
            metrics[f"skill/{rule}/{key}"] = value
        metrics[f"skill/{rule}/composite_success"] = float(composite[rule].success.mean())
    exact = model_check(pi_m, skill, states, exp, visits)
    metrics.update({f"skill/exact/{key}": value for key, value in exact.items()})
    if ref is not None:
        for key, value in learned_agreement(pi_m, ref, uniform, visits).items():
            metrics[f"skill/baseline/{key}"] = value
    return {**metrics, **h2}, arrays


def _cell(value: float) -> str:
    return "–" if value is None or math.isnan(value) else f"{value:.3f}"


def markdown(metrics: dict[str, float], title: str) -> str:
    """``verify.md``: one row per rule, learned and exact figures side by side."""
    known = (*RULE_NAMES, *TABLE_RULES)
    rules = [r for r in known if f"skill/{r}/agreement_visited" in metrics]
    get = metrics.get
    lines = [
        f"# {title}",
        "",
        "| rule | agreement uniform | agreement visited | composite success | pi_M success "
        "| exact agreement uniform | exact agreement visited | exact M' from Q_M, visited |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for rule in rules:
        cells = [
            get(f"skill/{rule}/agreement_uniform"),
            get(f"skill/{rule}/agreement_visited"),
            get(f"skill/{rule}/composite_success"),
            get("skill/pi_m_success"),
            get(f"skill/exact/{rule}/agreement_uniform"),
            get(f"skill/exact/{rule}/agreement_visited"),
            get(f"skill/exact/{rule}/learned_q_agreement_visited"),
        ]
        lines.append(f"| {rule} | " + " | ".join(_cell(c) for c in cells) + " |")
    if "skill/states" in metrics:
        seen = f"skill states in pi_M's experience: {int(get('skill/states'))}"
    else:
        seen = f"skill observations in pi_M's experience: {int(get('skill/observations'))}"
    lines += [
        "",
        f"- {seen} ({int(get('skill/experience_steps'))} transitions); greedy pi_M spends "
        f"{get('skill/pi_m_visit_fraction'):.0%} of its steps in the skill",
    ]
    if "skill/exact/stochastic_pairs" not in metrics:
        lines.append(
            "- no exact-model check: the neural agent has no discrete states to build a "
            "model of M on"
        )
    else:
        lines += exact_notes(metrics)
    if "skill/baseline/agreement_visited" in metrics:
        lines.append(
            "- baseline, pi_M vs pi_M of another training seed: "
            f"{_cell(get('skill/baseline/agreement_uniform'))} uniform, "
            f"{_cell(get('skill/baseline/agreement_visited'))} visited"
        )
    return "\n".join(lines + [""])


def exact_notes(metrics: dict[str, float]) -> list[str]:
    """The lines of ``verify.md`` on the exact-model check (tabular agents)."""
    get = metrics.get
    return [
        f"- stochastic (s, a) pairs (more than one successor): "
        f"{get('skill/exact/stochastic_pairs'):.1%} of pairs, "
        f"{get('skill/exact/stochastic_transitions'):.1%} of transitions; skill pairs "
        f"that both stay and leave: {get('skill/exact/mixed_exit_pairs'):.1%}",
        f"- pi_M vs the estimated model's optimal policy: "
        f"{_cell(get('skill/exact/learned_vs_model_agreement_uniform'))} uniform, "
        f"{_cell(get('skill/exact/learned_vs_model_agreement_visited'))} visited; Q_M on skill "
        f"transitions: Bellman residual {get('skill/exact/bellman_residual'):.2f}, "
        f"Q_M - Q* {get('skill/exact/q_gap'):+.2f}",
    ]
