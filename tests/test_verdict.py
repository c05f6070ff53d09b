"""The Hypothesis 2 verdict: hand-made units, and the unit measures on a real arena."""

import numpy as np
import pytest

from pipeline.arena.episodes import make_arena_batch
from pipeline.mdp.rules import EXIT_VALUE
from pipeline.skills.h2.measures import H2Settings, exit_errors, unit_measures
from pipeline.skills.h2.verdict import Margins, Thresholds, Unit, decide

M = Margins(success_margin=0.03, return_margin=1.0, unit_loss=0.10)
TH = Thresholds(
    exact_agreement=1.0,
    a1_margin=-0.03,
    a1_min=0.90,
    t5_margin=0.01,
    margins={"qlearning": M},
    replicates=500,
    seed=0,
)
ARENAS = ("obstacles", "wall_hole", "corridor")


def units(a1, t5, lose_share, exact=1.0, seeds=3, starts=400):
    """Units whose composite fails on ``lose_share`` of the starts where pi_M succeeds."""
    out = []
    for arena in ARENAS:
        for seed in range(seeds):
            d = np.zeros(starts)
            d[: int(lose_share * starts)] = -1.0
            out.append(
                Unit(
                    arena,
                    seed,
                    a1,
                    a1_floor=0.93,
                    t5=t5,
                    t5_floor=0.02,
                    d_success=d,
                    d_return=60.0 * d,
                    exact=exact,
                )  # fmt: skip
            )
    return out


def test_pi_m_prime_equal_to_pi_m_passes_every_criterion():
    v = decide(units(a1=1.0, t5=0.0, lose_share=0.0), TH, M)
    assert v.verdict == "pass" and v.failed == []
    assert v.pooled["d_success"] == v.pooled["d_success_lo"] == 0.0
    assert set(v.arenas) == set(ARENAS) and v.arenas["corridor"]["seeds"] == 3


def test_a_policy_that_always_turns_fails_b_c_and_d():
    v = decide(units(a1=0.30, t5=0.40, lose_share=0.6), TH, M)
    assert v.verdict == "fail" and v.failed == ["b", "c", "d"]


def test_a_broken_construction_fails_a_alone():
    v = decide(units(a1=1.0, t5=0.0, lose_share=0.0, exact=0.97), TH, M)
    assert v.failed == ["a"]


def test_a_small_loss_inside_the_margin_passes_and_one_outside_fails():
    assert decide(units(a1=0.95, t5=0.02, lose_share=0.01), TH, M).verdict == "pass"
    assert decide(units(a1=0.95, t5=0.02, lose_share=0.05), TH, M).failed == ["d"]


def test_agents_without_an_exact_model_skip_a():
    assert decide(units(a1=1.0, t5=0.0, lose_share=0.0, exact=None), TH, M).verdict == "pass"


def test_no_unit_is_refused():
    with pytest.raises(ValueError, match="no Hypothesis 2 unit"):
        decide([], TH, M)


def test_seeds_of_an_arena_on_different_starts_are_refused():
    ragged = units(a1=1.0, t5=0.0, lose_share=0.0)
    ragged[1] = Unit(**{**vars(ragged[1]), "d_success": np.zeros(10), "d_return": np.zeros(10)})
    with pytest.raises(ValueError, match="same starts"):
        decide(ragged, TH, M)


def test_an_agent_without_calibrated_margins_is_refused_with_the_fix():
    assert TH.for_agent("qlearning") == M
    with pytest.raises(ValueError, match="verdict.margins.dqn: calibrate"):
        TH.for_agent("dqn")


def test_the_margins_of_each_agent_decide_d():
    lose = units(a1=0.95, t5=0.02, lose_share=0.05)
    wide = Margins(success_margin=0.10, return_margin=10.0, unit_loss=0.10)
    assert decide(lose, TH, M).failed == ["d"]
    assert decide(lose, TH, wide).verdict == "pass"


def towards_light(obs):
    bearing = np.asarray(obs)[:, 1]
    return np.where(bearing > 0.3, 1, np.where(bearing < -0.3, 2, 0))


def always_left(obs):
    return np.ones(len(obs), dtype=np.int64)


def test_unit_measures_of_pi_m_itself_and_of_always_turning_in_a_real_arena():
    """The whole open arena as the skill: pi_M' = pi_M costs nothing, always-left loses."""
    batch = make_arena_batch("open", copies=16)
    try:
        starts = batch.sample_starts(np.random.default_rng(1), 32)
        metrics, arrays = unit_measures(
            batch,
            towards_light,
            {"same": towards_light, "left": always_left},
            lambda obs: np.ones(len(obs), dtype=bool),
            starts,
            H2Settings(starts=32, visits=64, loss_small=1.0, loss_large=5.0),
            0.98,
            np.random.default_rng(2),
        )
    finally:
        batch.close()
    assert metrics["skill/h2/pi_m_success"] == 1.0 and metrics["skill/h2/visits"] == 64
    assert metrics["skill/same/a1"] == 1.0 and metrics["skill/same/mean_loss"] == 0.0
    assert metrics["skill/same/d_success"] == 0.0 and metrics["skill/same/mcnemar_p"] == 1.0
    assert metrics["skill/left/mean_loss"] > 0 and metrics["skill/left/paired_success"] < 0.5
    lost = metrics["skill/left/mcnemar_only_pi_m"]
    assert lost == metrics["skill/left/timeouts"] + metrics["skill/left/boundary_exits"] > 16
    assert metrics["skill/left/mcnemar_p"] < 0.001
    assert np.array_equal(arrays["success_same"], arrays["success_pi_m"])


class ZeroValues:
    """An R' that knows nothing: every Q-value and value of M is 0; the skill is given."""

    n_actions, gamma = 3, 0.98

    def __init__(self, in_skill):
        self.in_skill = in_skill

    def q_sa(self, obs, a):
        return np.zeros(len(obs))

    def value(self, obs):
        return np.zeros(len(obs))


LIGHT = np.array([2.0, 3.5])  # conf/arena/open.yaml


def exits_from_visits(skill):
    batch = make_arena_batch("open", copies=16)
    try:
        starts = batch.sample_starts(np.random.default_rng(4), 24)
        poses, t0 = starts, np.zeros(len(starts), dtype=np.int64)
        keep = skill(batch.reset(np.arange(16), starts[:16])[:16])
        poses, t0 = poses[:16][keep], t0[:16][keep]
        return len(poses), exit_errors(
            batch, ZeroValues(skill), EXIT_VALUE, towards_light, towards_light, poses, t0, 0.98
        )
    finally:
        batch.close()


def test_at_the_light_exit_value_pays_exactly_what_the_exit_is_worth():
    """The whole arena as the skill: every exit is the light, where V_M = 0 is the truth."""
    n, out = exits_from_visits(lambda obs: np.ones(len(obs), dtype=bool))
    assert n == 16 and len(out["exit_paid"]) == 16
    assert np.all(out["exit_paid"] == 100.0) and np.array_equal(out["exit_paid"], out["exit_worth"])


def test_an_r_prime_that_knows_nothing_underpays_every_exit_on_the_way_to_the_light():
    far = lambda obs: np.asarray(obs)[:, 0] > 1.5  # noqa: E731 (light distance, m)
    n, out = exits_from_visits(far)
    assert n > 0 and len(out["exit_pose"]) == n
    light_distance = np.hypot(*(out["exit_pose"][:, :2] - LIGHT).T)
    assert np.all(light_distance > 1.5 - 0.1)  # the last pose inside the skill
    assert np.all(out["exit_paid"] == 0.0) and np.all(out["exit_worth"] > 50.0)
