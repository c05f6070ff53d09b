"""Timings of the solver at arena scale (``python -m pipeline.mdp bench``)."""

import time
from collections.abc import Callable
from typing import TypeVar

import numpy as np

from pipeline.mdp.estimate import estimate_mdp
from pipeline.mdp.finite import q_values
from pipeline.mdp.random_mdps import random_skill_problem, random_sparse_mdp
from pipeline.mdp.rules import RULES
from pipeline.mdp.skill import agreement, skill_mdp

T = TypeVar("T")
#: Shape of the arena's discretised model that ``estimate_mdp`` is timed on.
ARENA_STATES, ARENA_ACTIONS = 20_480, 3


def _timed(lines: list[str], label: str, fn: Callable[[], T]) -> T:
    start = time.perf_counter()
    result = fn()
    lines.append(f"{label:<64} {time.perf_counter() - start:7.3f} s")
    return result


def run_bench(
    n_states: int = 20_000,
    n_actions: int = 5,
    n_successors: int = 4,
    gamma: float = 0.99,
    n_transitions: int = 3_000_000,
    seed: int = 0,
) -> list[str]:
    """Time ``q_values``, ``skill_mdp`` and ``estimate_mdp`` on large sparse models.

    Two models of ``n_states`` x ``n_actions`` with ``n_successors`` random successors per
    ``(s, a)`` are solved: a plain random MDP without terminal states (the worst case for
    value iteration) and a random stochastic skill problem
    (:mod:`pipeline.mdp.random_mdps`) with only 3 terminal states and half of its states
    in the skill, whose skill MDPs are then built. ``estimate_mdp`` is timed on uniformly
    random transitions over 20,480 states x 3 actions, 1 % of them ending an episode.

    Args:
        n_states: States of the solved model.
        n_actions: Actions of the solved model.
        n_successors: Successors per ``(s, a)``.
        gamma: Discount factor.
        n_transitions: Transitions fed to ``estimate_mdp``.
        seed: Seed of the random generator.

    Returns:
        Report lines, one per timed step plus a sanity line.

    """
    rng = np.random.default_rng(seed)
    lines: list[str] = []
    plain = random_sparse_mdp(rng, n_states, n_actions, n_successors, gamma)
    label = f"q_values, plain random MDP {n_states} x {n_actions}, gamma {gamma}, tol 1e-10"
    _timed(lines, label, lambda: q_values(plain))
    mdp, skill = _timed(
        lines,
        f"random skill problem: {n_states} x {n_actions}, {n_successors} successors",
        lambda: random_skill_problem(
            rng,
            n_states,
            n_actions,
            "stochastic",
            n_successors=n_successors,
            gamma=gamma,
            sparse=True,
            terminal_fraction=0.0,
            skill_fraction=0.5,
        ),
    )
    q = _timed(lines, f"q_values(M) of the skill problem, gamma {gamma}", lambda: q_values(mdp))
    skill_mdps = {
        rule.name: _timed(
            lines,
            f"skill_mdp(M, rule={rule.name!r}), {int(skill.sum())} skill states",
            lambda rule=rule: skill_mdp(mdp, skill, q, rule),
        )
        for rule in RULES
    }
    q_skill = _timed(
        lines, "q_values(M') for exit_value", lambda: q_values(skill_mdps["exit_value"])
    )[:-1]
    lines.append(
        f"  exit_value: agreement {agreement(q[skill], q_skill, np.ones(len(q_skill), bool)):.4f}, "
        f"max |Q_M' - Q_M| {np.max(np.abs(q_skill - q[skill])):.1e}"
    )
    experience = _random_experience(rng, n_transitions)
    _timed(
        lines,
        f"estimate_mdp: {n_transitions:,} transitions, {ARENA_STATES} x {ARENA_ACTIONS}",
        lambda: estimate_mdp(*experience, ARENA_STATES, ARENA_ACTIONS, gamma),
    )
    return lines


def _random_experience(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """Uniformly random ``(s, a, r, s_next, done)``; 1 % end at +100 or -1."""
    done = rng.random(n) < 0.01
    reward = np.where(done, rng.choice([100.0, -1.0], n), 0.0)
    s, s_next = rng.integers(0, ARENA_STATES, (2, n))
    return s, rng.integers(0, ARENA_ACTIONS, n), reward, s_next, done
