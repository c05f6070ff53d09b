"""The hierarchy's runs: one learner and seed trained, or one policy scored, each a job.

* :func:`learn_run`: an options learner (:func:`~pipeline.hierarchy.learner.learn_options`)
  in the configured arena; writes ``q_high.npz``, ``learning_curve.csv`` and ``metrics.json``
  (``eval/success_rate`` on the default layout's evaluation starts).
* The flat learners are train-stage runs (:func:`plan`), at the same budget, curve interval
  and evaluation starts.
* :func:`score_run`: the selected policy of a finished run on the held-out suite
  (``score.json``), or a pi_M of the study zero-shot on the default layout.
"""

import logging
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from pipeline.agents import registry
from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.arena.evaluate import Policy, evaluate
from pipeline.arena.robot import RobotSpec
from pipeline.core.config import load_group
from pipeline.core.io import load_npz, save_json, save_npz
from pipeline.core.paths import train_dir
from pipeline.core.timings import save_curve, save_metrics
from pipeline.design.suite import load_suite, suite_score
from pipeline.factors.jobs import Job
from pipeline.hierarchy.inputs import OPTION_AGENT, agent_config, load_options
from pipeline.hierarchy.learner import availability, learn_options
from pipeline.hierarchy.options import HighLevelPolicy
from pipeline.hierarchy.settings import LEARNERS, ZERO_SHOT, HierarchySettings

log = logging.getLogger(__name__)
MODULE = "pipeline.hierarchy"
#: The learner whose runs take longest (jobs start in this order, so none runs alone last).
LONGEST = "flat_dqn"
#: What a flat learner's run is: the study's train stage.
TRAIN_STAGE = "pipeline.stages.train"
#: The greedy success column of ``learning_curve.csv``: the train stage's, in every run.
CURVE_COLUMN = "train/greedy_success_rate"


def eval_starts(s: HierarchySettings, batch: ArenaBatch) -> np.ndarray:
    """The default layout's final evaluation starts (the train stage's ``eval``)."""
    return batch.sample_starts(np.random.default_rng(s.eval.seed), s.eval.episodes)


def high_level(s: HierarchySettings, learner: str, seed: int, q: np.ndarray) -> HighLevelPolicy:
    """The greedy high level of ``q`` with the options of ``learner`` and ``seed``."""
    robot = RobotSpec.from_dict(load_group("robot", "default"))
    disc = registry.get(OPTION_AGENT).states(agent_config(s), robot.n_sensors)
    options = load_options(s, s.study_seed(seed), LEARNERS[learner][1], disc, robot.n_sensors)
    n_actions = robot.n_actions
    return HighLevelPolicy(q, availability(options, disc, n_actions), disc, options, n_actions)


def learn_run(s: HierarchySettings, learner: str, seed: int, out: Path) -> dict[str, float]:
    """Train the options learner ``learner`` of ``seed`` and write its run into ``out``.

    The run is an MLflow run (``s.tracking``) under the hierarchy's sweep, with the curve.
    """
    from pipeline.tracking import tracked_run

    with tracked_run(tracking_config(s), run_config(s, learner, seed, out)) as tracker:
        metrics = _learn(s, learner, seed, out)
        tracker.log_outputs(out)
    return metrics


def _learn(s: HierarchySettings, learner: str, seed: int, out: Path) -> dict[str, float]:
    update, policy = LEARNERS[learner]
    agent, cfg = registry.get(OPTION_AGENT), agent_config(s)
    batch = make_arena_batch(s.arena, num_threads=1)
    try:
        disc = agent.states(cfg, batch.robot.n_sensors)
        options = load_options(s, s.study_seed(seed), policy, disc, batch.robot.n_sensors)
        result = learn_options(batch, disc, options, cfg, str(update), np.random.default_rng(seed))
        n_actions = batch.robot.n_actions
        greedy = HighLevelPolicy(result.q, result.avail, disc, options, n_actions).bind(batch)
        ev = evaluate(batch, greedy, eval_starts(s, batch), record=0)
    finally:
        batch.close()
    shares = result.choice_ticks / max(result.choice_ticks.sum(), 1)
    metrics = {
        "eval/success_rate": float(ev.success.mean()),
        "eval/mean_steps": float(ev.steps.mean()),
        "train/steps": float(result.steps),
        "train/selected_step": float(result.selected_step),
        "train/wall_s": result.wall_s,
        **{
            f"train/ticks_share/{name}": float(v)
            for name, v in zip(choice_names(options), shares, strict=True)
        },
    }
    meta = {"learner": learner, "seed": seed, "study_seed": s.study_seed(seed), "arena": s.arena}
    save_npz(out / "q_high.npz", meta, q=result.q)
    save_curve(out, [{"step": st, CURVE_COLUMN: v} for st, v in result.curve])
    save_metrics(out, metrics)
    return metrics


def sweep_id(s: HierarchySettings) -> str:
    """The MLflow sweep every run of the hierarchy in ``s.arena`` belongs to."""
    return f"hierarchy-{s.arena}"


def tracking_config(s: HierarchySettings) -> dict[str, Any]:
    """``conf/tracking/<s.tracking>.yaml`` in the hierarchy's experiment and sweep."""
    node = {
        **load_group("tracking", s.tracking),
        "experiment": s.experiment,
        "sweep_id": sweep_id(s),
    }
    return OmegaConf.to_container(OmegaConf.create(node), resolve=True)  # the store's URI


def run_config(s: HierarchySettings, learner: str, seed: int, out: Path) -> dict[str, Any]:
    """The settings of one options run as MLflow params (and its tags: arena, agent, seed)."""
    return {
        **asdict(s),
        "arena": {"name": s.arena},
        "agent": {"name": learner},
        "seed": seed,
        "out_dir": str(out),
    }


def choice_names(options: Any) -> list[str]:
    """Names of the high level's choices: the primitive actions, then the options."""
    return ["straight", "left", "right", *(o.name for o in options)]


def run_policy(s: HierarchySettings, learner: str, seed: int, run: Path) -> Policy:
    """The selected policy of a finished run (an options learner's or a train stage's)."""
    if LEARNERS[learner][0] is None:
        agent = registry.get(LEARNERS[learner][1])
        return registry.load_model(agent, run, "train")[0].act
    _, data = load_npz(run / "q_high.npz")
    return high_level(s, learner, seed, data["q"])


def score_run(s: HierarchySettings, learner: str, seed: int, out: Path) -> dict[str, Any]:
    """Score one policy into ``out/score.json`` (see the module docstring)."""
    if learner.startswith(f"{ZERO_SHOT}/"):
        arena = learner.split("/", 1)[1]
        agent = registry.get(OPTION_AGENT)
        q, _ = registry.load_model(agent, train_dir(arena, OPTION_AGENT, seed, Path(s.study_dir)))
        batch = make_arena_batch(s.arena, num_threads=1)
        try:
            success = evaluate(batch, q.act, eval_starts(s, batch), record=0).success
        finally:
            batch.close()
        score = {"default": success.tolist()}
    else:
        suite = load_suite(s.suite)
        per_layout = suite_score(run_policy(s, learner, seed, out), suite)
        score = {name: v.tolist() for name, v in per_layout.items()}
    save_json(out / "score.json", score)
    return score


def plan(s: HierarchySettings, forwarded: Sequence[str], names: Sequence[str]) -> list[list[Job]]:
    """The jobs of ``names``: every seed's run, then its score on the held-out suite.

    ``names``: learners of :data:`~pipeline.hierarchy.settings.LEARNERS`, or :data:`ZERO_SHOT`
    (every pi_M of the study on the default layout, one job each); the :data:`LONGEST`
    learner's jobs come first.
    """
    learn, score = [], []
    longest_first = sorted((n for n in names if n != ZERO_SHOT), key=lambda n: n != LONGEST)
    for learner in longest_first:
        for seed in s.seeds:
            out = s.run_dir(learner, seed)
            if LEARNERS[learner][0] is None:
                args = flat_args(s, LEARNERS[learner][1], seed)
                learn.append(Job("train", args, out, TRAIN_STAGE))
            else:
                args = ("learn", f"learner={learner}", f"seed={seed}", *forwarded)
                learn.append(Job("learn", args, out, MODULE))
            args = ("score", f"learner={learner}", f"seed={seed}", *forwarded)
            score.append(Job("score", args, out, MODULE))
    if ZERO_SHOT in names:
        for arena in s.skill_arenas:
            for seed in sorted(set(s.study_seeds)):
                out = Path(s.out_dir) / ZERO_SHOT / arena / f"seed{seed}"
                args = ("score", f"learner={ZERO_SHOT}/{arena}", f"seed={seed}", *forwarded)
                learn.append(Job("score", args, out, MODULE))
    return [learn, score]


def flat_args(s: HierarchySettings, agent: str, seed: int) -> tuple[str, ...]:
    """A flat learner's train-stage run at the hierarchy's budget, curve and starts."""
    return (
        f"arena={s.arena}",
        f"agent={agent}",
        f"seed={seed}",
        f"agent.total_steps={s.budget}",
        f"agent.select_every_steps={s.eval_every}",
        f"agent.log_every_steps={s.eval_every}",
        f"agent.select_episodes={s.validation}",
        f"eval.seed={s.eval.seed}",
        f"eval.episodes={s.eval.episodes}",
        f"tracking={s.tracking}",
        f"tracking.experiment={s.experiment}",
        f"tracking.sweep_id={sweep_id(s)}",
        *s.stage_args,
    )
