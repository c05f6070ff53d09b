"""Skills as options: termination, the SMDP and intra-option updates, the measures, the command."""

import subprocess
import sys

import numpy as np
import pytest

from pipeline.agents.base import TableQ
from pipeline.agents.tabular.config import QLearningConfig
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import make_arena_batch
from pipeline.core.config import load_group
from pipeline.core.stats import seed_bootstrap
from pipeline.hierarchy.__main__ import main
from pipeline.hierarchy.learner import learn_options
from pipeline.hierarchy.measures import auc, option_preference, ratio_of_means, steps_to
from pipeline.hierarchy.options import NONE, Controller, Option
from pipeline.hierarchy.settings import ZERO_SHOT, load_settings, study_policies
from pipeline.hierarchy.smdp import (
    choices_available,
    intra_option_update,
    smdp_targets,
    smdp_update,
    state_values,
)
from pipeline.skills.predicate import Skill

SKILL = Skill.from_dict(load_group("skill", "near_obstacle"), 9)
DISC = Discretiser.from_agent(load_group("agent", "qlearning"), 9)
GAMMA = 0.98


def constant_policy(action: int) -> TableQ:
    """A Q-table whose greedy action is ``action`` in every state."""
    table = np.zeros((DISC.n_states, 3))
    table[:, action] = 1.0
    return TableQ(table, DISC, GAMMA)


def run_option(option: Option, pose: tuple[float, float, float], ticks: int = 40):
    """Run ``option`` alone from ``pose`` in wall_hole; per tick: (k, stop, in skill)."""
    batch = make_arena_batch("wall_hole", copies=1)
    try:
        obs = batch.reset(np.array([0]), np.array([pose]))
        assert SKILL.holds(obs)[0]  # it starts inside its initiation set
        c = Controller([option], 3, 1)
        c.start(np.array([0]), np.array([3]), DISC(obs))
        rows = []
        for _ in range(ticks):
            out = batch.step(c.actions(obs))
            c.advance(out.reward, GAMMA)
            stop = c.finished(out.obs, out.terminated | out.truncated)
            rows.append((int(c.k[0]), bool(stop[0]), bool(SKILL.holds(out.obs)[0])))
            obs = out.obs
            if stop[0]:
                c.clear(stop)
                assert c.choice[0] == NONE
                break
        return rows
    finally:
        batch.close()


def test_an_option_terminates_exactly_when_its_skill_predicate_turns_false():
    # 13 cm below the wall's lower face (y = 1.95), heading away from it, straight on
    rows = run_option(Option("straight", SKILL, constant_policy(0), cap=100), (2.5, 1.72, -1.5708))
    ks, stops, inside = zip(*rows, strict=True)
    first_out = inside.index(False)
    assert first_out >= 2  # it ran a few ticks inside the skill first
    assert stops.index(True) == first_out and all(inside[:first_out])
    assert ks[-1] == first_out + 1  # ticks run, the one that left the skill included


def test_an_option_that_stays_in_its_skill_terminates_at_its_cap():
    # along the wall, 5 cm below it: every tick stays near the wall
    rows = run_option(Option("along", SKILL, constant_policy(0), cap=7), (1.5, 1.8, 0.0))
    assert [r[2] for r in rows] == [True] * 7
    assert [r[1] for r in rows] == [False] * 6 + [True] and rows[-1][0] == 7


def chain_avail(n: int, option_states: list[int]) -> np.ndarray:
    initiation = np.zeros((1, n), bool)
    initiation[0, option_states] = True
    return choices_available(initiation, 2)


def test_the_smdp_update_on_a_hand_made_chain_equals_the_closed_form():
    # states 0..4 in a row; 4 is the light (+100, terminal). Choices: 0 right, 1 stay, 2 the
    # option "run right", available on 0..2. From 0 it runs 0 -> 1 -> 2 -> 3 and stops at 3
    # (outside its initiation set), collecting 0 reward in 3 ticks; from 3, right reaches 4.
    avail = chain_avail(5, [0, 1, 2])
    q = np.zeros((5, 3))
    ret = np.array([0.0 + GAMMA * 0 + GAMMA**2 * 0])
    for _ in range(3):  # sweeps of the same experience with alpha = 1 reach the fixed point
        smdp_update(q, avail, np.array([3]), np.array([0]), np.array([100.0]), np.array([1]),
                    np.array([4]), np.array([True]), 1.0, GAMMA)  # fmt: skip
        smdp_update(q, avail, np.array([0]), np.array([2]), ret, np.array([3]),
                    np.array([3]), np.array([False]), 1.0, GAMMA)  # fmt: skip
    assert q[3, 0] == pytest.approx(100.0)
    assert q[0, 2] == pytest.approx(GAMMA**3 * 100.0)  # Q(0, o) = gamma^k V(3), k = 3
    # V takes the max over the choices available: an option's value where it cannot start
    # does not count
    q[3, 2] = 1e6
    assert state_values(q[[3]], avail[[3]])[0] == pytest.approx(100.0)
    assert smdp_targets(np.array([1.0]), np.array([2]), np.array([10.0]), np.array([True]), 0.5)[
        0
    ] == pytest.approx(1.0)


def test_a_controller_discounts_an_options_rewards_by_its_own_ticks():
    c = Controller([Option("o", SKILL, constant_policy(0), 10)], 3, 1)
    c.start(np.array([0]), np.array([3]), np.array([0]))
    for r in (1.0, 2.0, 4.0):
        c.advance(np.array([r]), 0.5)
    assert c.ret[0] == pytest.approx(1.0 + 0.5 * 2.0 + 0.25 * 4.0) and c.k[0] == 3


def test_intra_option_updates_on_the_chain_reach_the_same_closed_form():
    # the same chain, tick by tick: the option's policy goes right (action 0) everywhere
    avail = chain_avail(5, [0, 1, 2])
    q = np.zeros((5, 3))
    ticks = [(0, 1, 0.0, False), (1, 2, 0.0, False), (2, 3, 0.0, False), (3, 4, 100.0, True)]
    for _ in range(4):
        for s, s_next, r, term in reversed(ticks):
            one = [np.array([v]) for v in (s, 0, r, s_next, term)]
            intra_option_update(q, avail, np.array([[0]]), *one, 1.0, GAMMA)
    assert q[0, 2] == pytest.approx(GAMMA**3 * 100.0)
    assert q[0, 0] == pytest.approx(GAMMA**3 * 100.0)  # the primitive learns from the same ticks
    assert q[3, 2] == 0.0  # never updated where the option cannot start


def test_steps_to_threshold_auc_and_the_speedup():
    steps, success = np.array([100, 200, 300, 400]), np.array([0.0, 0.5, 0.95, 1.0])
    assert steps_to(steps, success, 0.9, 400) == 300
    assert steps_to(steps, np.zeros(4), 0.9, 1000) == 1000  # never there: the budget
    assert auc(steps, success, 400) == pytest.approx((0 + 50 + 95 + 100) / 400)
    assert auc(steps, np.ones(4), 800) == pytest.approx(1.0)  # the last point holds
    flat, opts = np.array([900.0, 1000, 800]), np.array([300.0, 250, 200])
    point, lo, hi = seed_bootstrap(ratio_of_means, [flat, opts], np.random.default_rng(0), 500, 0.9)
    assert point == pytest.approx(2700 / 750) and lo <= point <= hi and lo > 2


def test_the_learner_counts_every_tick_an_option_takes_as_a_step():
    spec = load_group("agent", "qlearning")
    spec.update(total_steps=1600, select_every_steps=800, select_episodes=4, log_every_steps=800)
    cfg = QLearningConfig.from_dict(spec)
    batch = make_arena_batch("wall_hole", copies=16)
    try:
        options = [Option("straight", SKILL, constant_policy(0), cap=5)]
        result = learn_options(batch, DISC, options, cfg, "smdp", np.random.default_rng(0))
    finally:
        batch.close()
    assert result.steps == 1600 and result.choice_ticks.sum() == 1600
    assert result.choice_ticks[3] > 0  # the option ran
    assert [s for s, _ in result.curve] == [800, 1600]
    assert not result.avail[:, 3][np.arange(0, DISC.n_states, 512)].any()  # no ray near: no option


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ([], "error: study artefact "),
        (["arena=maze"], "error: unknown arena 'maze': conf/arena/ has "),
        (["learners=[options,tree_search]"], "error: unknown learner 'tree_search': learners are"),
        (["budget=0"], "error: budget >= 1"),
    ],
)
def test_the_command_refuses_bad_input_in_one_line_before_any_work(tmp_path, args, message):
    paths = [f"study_dir={tmp_path}/none", f"out_dir={tmp_path}/out", f"report_dir={tmp_path}/rep"]
    with pytest.raises(SystemExit) as stopped:
        main([*paths, *args])
    said = str(stopped.value.code)
    assert said.startswith(message) and "\n" not in said
    assert not (tmp_path / "out").exists() and not (tmp_path / "rep").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run"], "error: run LEARNER: no learner given; learners are options, "),
        (["run", "tree_search"], "error: run LEARNER: unknown learner 'tree_search'; learners"),
        (["run", "flat_dqn", "size=huge"], "error: unknown size 'huge': hierarchy.yaml has sizes "),
    ],
)
def test_run_refuses_an_unknown_learner_or_size_in_one_line(tmp_path, args, message):
    with pytest.raises(SystemExit) as stopped:
        main([*args, f"out_dir={tmp_path}/out"])
    said = str(stopped.value.code)
    assert said.startswith(message) and "\n" not in said and not (tmp_path / "out").exists()


def test_a_size_sets_its_values_and_an_override_wins_over_them():
    smoke = load_settings(overrides=["size=smoke"])
    assert (smoke.budget, smoke.seeds, smoke.suite) == (6400, [0, 1], "gauntlet-smoke")
    assert load_settings(overrides=["size=smoke", "budget=9600"]).budget == 9600
    assert load_settings().size == "full" and load_settings().suite == "gauntlet"


def test_each_run_reads_only_the_study_artefacts_it_needs():
    assert study_policies(["flat_qlearning", "flat_dqn"]) == set()  # from scratch
    assert study_policies(["options"]) == {"retrain"}  # pi_M' as options
    assert study_policies(["options_pi_m", ZERO_SHOT]) == {"train"}  # pi_M
    assert study_policies([f"{ZERO_SHOT}/corridor"]) == {"train"}  # one zero-shot job


def test_a_missing_study_artefact_is_named_with_how_to_make_it(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "pipeline.hierarchy", f"study_dir={tmp_path}/none"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )  # fmt: skip
    last = done.stderr.strip().splitlines()[-1]
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert last.startswith(f"error: study artefact {tmp_path}/none/retrain/obstacles-qlearning-")
    assert last.endswith("not found: run the study (dvc repro) or set study_dir= to where it "
                         "wrote its artefacts")  # fmt: skip
    assert not any(p.name != "none" for p in tmp_path.iterdir())


def test_option_preference_compares_the_best_option_with_the_best_primitive_where_updated():
    q = np.full((4, 4), 20.0)  # 3 primitives and one option; state 3 never updated
    q[0] = [1.0, 2.0, 0.0, 5.0]  # the option leads by 3
    q[1] = [4.0, 0.0, 0.0, 1.0]  # a primitive leads by 3
    q[2] = [9.0, 9.0, 9.0, 9.0]  # outside the skill: not counted
    in_skill = np.array([True, True, False, True])
    share, gap = option_preference(q, in_skill, 3, 20.0)
    assert share == 0.5 and gap == pytest.approx(0.0)
    assert np.isnan(option_preference(q, np.zeros(4, bool), 3, 20.0)[0])
