"""Evaluation suites: seeded held-out layouts and starts; suite scores and their CI over seeds."""

import re

import numpy as np
import pytest
from support import compose_config, run_module

from pipeline.core.config import load_group
from pipeline.design.family import load_family, resolve_params
from pipeline.design.scoring import combine_seeds, score_train_dir
from pipeline.design.suite import build_suite, load_suite, suite_score

TINY = {
    "name": "tiny",
    "families": ["obstacles", "wall_hole"],
    "count": 2,
    "starts": 3,
    "seed": 11,
    "params": "sampled",
}


def test_a_suite_is_the_same_for_the_same_seed():
    a, b = build_suite(TINY), build_suite(TINY)
    assert a.layouts == b.layouts and a.params == b.params
    assert all(np.array_equal(x, y) for x, y in zip(a.starts, b.starts, strict=True))
    other = build_suite({**TINY, "seed": 12})
    assert other.layouts != a.layouts


def test_a_suite_holds_count_layouts_per_family_each_with_its_starts():
    suite = build_suite(TINY)
    assert [layout.name for layout in suite.layouts] == [
        "tiny-obstacles-00", "tiny-obstacles-01", "tiny-wall_hole-00", "tiny-wall_hole-01",
    ]  # fmt: skip
    for layout, starts, params in zip(suite.layouts, suite.starts, suite.params, strict=True):
        s = layout.start
        assert starts.shape == (3, 3)
        assert np.all((starts[:, 0] >= s.x[0]) & (starts[:, 0] <= s.x[1]))
        family = load_family(layout.name.split("-")[1])
        assert resolve_params(family, params) == params  # drawn within the ranges


def test_adding_a_family_leaves_the_other_layouts_alone():
    two = build_suite(TINY)
    three = build_suite({**TINY, "families": [*TINY["families"], "corridor"]})
    assert three.layouts[:4] == two.layouts


def test_default_params_vary_only_the_generator_seed():
    suite = build_suite({**TINY, "params": "default"})
    assert suite.params == ({},) * 4
    assert suite.layouts[2].walls == suite.layouts[3].walls  # wall_hole: nothing random


def test_a_family_that_never_gives_a_usable_layout_is_named():
    narrow = load_family("wall_hole")
    narrow["params"]["hole_width"] = {"low": 0.1, "high": 0.15, "default": 0.1}
    with pytest.raises(
        ValueError, match="suite tiny: family wall_hole gave no usable layout 0 in 3 draws"
    ):
        build_suite({**TINY, "families": ["obstacles", narrow], "attempts": 3})
    with pytest.raises(ValueError, match="params must be 'sampled' or 'default'"):
        build_suite({**TINY, "params": "random"})


def test_the_shipped_suites_build():
    suite = load_suite("smoke")
    assert len(suite.layouts) == 8 and all(len(s) == 4 for s in suite.starts)
    assert load_group("suite", "heldout")["count"] == 20


def test_combine_seeds_gives_the_mean_and_a_ci_over_seeds():
    seeds = [
        {"a": np.array([1, 1, 0, 1]), "b": np.array([1, 0, 0, 0])},  # 0.5
        {"a": np.array([1, 1, 1, 1]), "b": np.array([1, 1, 0, 1])},  # 0.875
        {"a": np.array([1, 1, 1, 0]), "b": np.array([0, 1, 0, 1])},  # 0.625
    ]
    score = combine_seeds(seeds, replicates=4000, seed=1)
    assert score.mean == pytest.approx(2 / 3) and score.per_seed == (0.5, 0.875, 0.625)
    assert score.lo < score.mean < score.hi and score.lo >= 0.0 and score.hi <= 1.0
    assert score.per_layout == pytest.approx({"a": 10 / 12, "b": 6 / 12})
    assert combine_seeds(seeds, replicates=4000, seed=1) == score
    assert score.metrics()["suite/seeds"] == 3.0
    same = combine_seeds([{"a": np.ones(4)}] * 3, replicates=500)
    assert (same.mean, same.lo, same.hi) == (1.0, 1.0, 1.0)


def test_combine_seeds_refuses_no_seed_and_mismatched_suites():
    with pytest.raises(ValueError, match="no training seed to combine"):
        combine_seeds([])
    with pytest.raises(ValueError, match="seed 1 was scored on other layouts"):
        combine_seeds([{"a": np.ones(2)}, {"b": np.ones(2)}])


def test_a_trained_policy_scores_in_0_1_and_the_same_twice(tmp_path):
    from pipeline.stages.train import run

    suite = build_suite(TINY)
    per_seed = []
    for seed in (0, 1):
        out = tmp_path / f"seed{seed}"
        run(
            compose_config(
                "arena=wall_hole",
                "tracking=off",
                f"out_dir={out}",
                f"seed={seed}",
                "agent.total_steps=640",
                "arena.copies=8",
                "agent.select_episodes=0",
                "eval.episodes=8",
                "eval.trajectories=2",
            )  # fmt: skip
        )
        scores = score_train_dir(out, suite)
        assert list(scores) == [layout.name for layout in suite.layouts]
        assert all(s.dtype == bool and s.shape == (3,) for s in scores.values())
        again = score_train_dir(out, suite)
        assert all(np.array_equal(scores[k], again[k]) for k in scores)
        per_seed.append(scores)
    score = combine_seeds(per_seed)
    assert 0.0 <= score.lo <= score.mean <= score.hi <= 1.0
    with pytest.raises(FileNotFoundError, match="run the train stage with agent=dqn"):
        score_train_dir(tmp_path / "seed0", suite, agent="dqn")
    proc = run_module("pipeline.design.scoring", "smoke", "seed0", "seed1", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stdout.splitlines() if "argv[0]" not in line]  # PyBullet's
    assert [line.split(":")[0] for line in lines[:2]] == ["seed0", "seed1"]
    assert re.fullmatch(
        r"suite smoke \(8 layouts, 32 starts\), 2 seeds: [01]\.\d{3} \[[01]\.\d{3}, [01]\.\d{3}\] "
        r"\(95% CI\)",
        lines[2],
    )
    missing = run_module("pipeline.design.scoring", "smoke", "nowhere", cwd=tmp_path)
    assert missing.returncode == 1 and missing.stderr.splitlines()[-1].startswith(
        "error: artefact nowhere"
    )


def test_a_policy_that_always_turns_left_never_succeeds():
    """A fixed policy: a ring on the spot reaches no light, whatever the layout."""
    suite = build_suite({**TINY, "count": 1})
    scores = suite_score(lambda obs: np.ones(len(obs), dtype=np.int64), suite)
    assert all(not s.any() for s in scores.values())
