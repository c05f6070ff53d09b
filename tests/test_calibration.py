"""Calibrated margins of criterion (d): the learner's own noise passes them by design."""

import numpy as np
import pytest

from pipeline.skills.h2.calibration import CalibrationSettings, derive_margins, floor_pairs
from pipeline.skills.h2.verdict import Margins, Thresholds, Unit, decide

SETTINGS = CalibrationSettings(seeds=[5, 6, 7], studies=100, quantile=0.95, replicates=200, seed=0)
ARENAS = ("obstacles", "wall_hole", "corridor")


def floor_population(rng, units, starts=300, hard=0.03):
    """Floor units: each loses a seed-specific share (up to ``hard``) of shared hard starts."""
    success, returns = {}, {}
    for arena in ARENAS:
        d = np.zeros((units, starts))
        for u in range(units):
            lost = rng.choice(starts, rng.integers(0, int(hard * starts) + 1), replace=False)
            d[u, lost] = -1.0
            won = rng.choice(starts, rng.integers(0, int(hard * starts / 2) + 1), replace=False)
            d[u, won] = 1.0
        success[arena] = d
        returns[arena] = 40.0 * d + rng.normal(0, 2.0, d.shape)
    return success, returns


def test_every_ordered_pair_of_distinct_seeds_is_a_floor_unit():
    assert floor_pairs([5, 6, 7]) == [(5, 6), (5, 7), (6, 5), (6, 7), (7, 5), (7, 6)]


def test_a_floor_without_noise_gets_the_smallest_margins_the_design_resolves():
    zeros = {a: np.zeros((4, 500)) for a in ARENAS}
    margins, detail = derive_margins(zeros, zeros, seeds=3, settings=SETTINGS)
    assert margins == Margins(success_margin=0.002, return_margin=0.01, unit_loss=0.002)
    assert detail["calibration/units"] == 12


def test_the_floor_of_fresh_seeds_passes_d_under_margins_from_calibration_seeds():
    rng = np.random.default_rng(3)
    calib_s, calib_r = floor_population(rng, units=6)
    margins, _ = derive_margins(calib_s, calib_r, seeds=3, settings=SETTINGS)
    assert margins.success_margin > 0.002 and margins.return_margin > 0.01
    th = Thresholds(1.0, -1.0, 0.0, 1.0, {"x": margins}, replicates=300, seed=1)
    passed = []
    for trial in range(12):  # fresh floors: other seeds of the same learner
        test_s, test_r = floor_population(np.random.default_rng(100 + trial), units=3)
        floor = [
            Unit(a, i, 1.0, 1.0, 0.0, 0.0, test_s[a][i], test_r[a][i])
            for a in ARENAS
            for i in range(3)
        ]
        passed.append(decide(floor, th, margins).verdict == "pass")
    assert np.mean(passed) >= 0.75


def test_a_real_loss_beyond_the_floor_still_fails_under_the_calibrated_margins():
    rng = np.random.default_rng(4)
    calib_s, calib_r = floor_population(rng, units=6)
    margins, _ = derive_margins(calib_s, calib_r, seeds=3, settings=SETTINGS)
    th = Thresholds(1.0, -1.0, 0.0, 1.0, {"x": margins}, replicates=300, seed=1)
    d = np.zeros(300)
    d[:30] = -1.0  # 10 % of the starts lost in every unit
    losing = [Unit(a, i, 1.0, 1.0, 0.0, 0.0, d, 40.0 * d) for a in ARENAS for i in range(3)]
    assert decide(losing, th, margins).failed == ["d"]


def test_calibration_settings_are_checked():
    with pytest.raises(ValueError, match="two distinct"):
        CalibrationSettings(seeds=[5, 5], studies=10, quantile=0.95, replicates=10, seed=0)
    with pytest.raises(ValueError, match="quantile"):
        CalibrationSettings(seeds=[5, 6], studies=10, quantile=1.0, replicates=10, seed=0)
