"""Equivalence margins of criterion (d) calibrated on the learner's own noise (pure numpy).

The *noise floor* of a unit is pi_M of another training seed used inside the skill (the
composite ``floor``): what criterion (d) sees when pi_M' is as good as relearning M. On
calibration seeds that are not the study's, every ordered pair of distinct seeds ``(i, j)``
is a floor unit (pi_M of ``i`` outside, of ``j`` inside, on the study's paired starts).

:func:`derive_margins` simulates ``studies`` studies of the test's size (``seeds`` units per
arena, drawn with replacement from the calibration units) and takes, at ``quantile``:

* ``success_margin``: the largest absolute end of the pooled 90 % CI of the floor's paired
  success difference (:func:`~pipeline.core.stats.shared_start_bootstrap`), so the floor
  itself passes (d) in that share of studies;
* ``return_margin``: the same for the discounted return;
* ``unit_loss``: the worst unit's success loss.

No margin is below one start's worth (``1 / starts``): a difference of one start in a
thousand is the smallest the design resolves.
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from pipeline.core.stats import shared_start_bootstrap
from pipeline.skills.h2.verdict import Margins


@dataclass
class CalibrationSettings:  # not frozen: it is also the schema of its config block
    """``calibration`` of ``conf/verify.yaml``."""

    seeds: list[int]
    studies: int
    quantile: float
    replicates: int
    seed: int

    def __post_init__(self) -> None:
        if len(set(self.seeds)) < 2:
            raise ValueError("calibration.seeds needs at least two distinct training seeds")
        if not 0.5 <= self.quantile < 1 or self.studies < 1 or self.replicates < 1:
            raise ValueError(
                "calibration needs 0.5 <= quantile < 1, studies >= 1 and replicates >= 1"
            )


def floor_pairs(seeds: list[int]) -> list[tuple[int, int]]:
    """Every ordered pair ``(seed, floor seed)`` of distinct calibration seeds."""
    return [(i, j) for i in seeds for j in seeds if i != j]


def _endpoint(stat: tuple[float, float, float]) -> float:
    return max(abs(stat[1]), abs(stat[2]))


def _round_up(x: float, digits: int) -> float:
    scale = 10**digits
    return math.ceil(x * scale - 1e-9) / scale


def derive_margins(
    success: Mapping[str, np.ndarray],
    returns: Mapping[str, np.ndarray],
    seeds: int,
    settings: CalibrationSettings,
) -> tuple[Margins, dict[str, float]]:
    """The margins of (d) from the floor's calibration units (module docstring).

    Args:
        success: ``{arena: (units, starts)}`` per-start success differences of the floor.
        returns: the same for the discounted return.
        seeds: units per arena of the study the margins are for.
        settings: the calibration settings.

    Returns:
        The margins (success and unit loss rounded up to 0.001, the return to 0.01) and the
        numbers they come from (``calibration/*``).

    """
    rng = np.random.default_rng(settings.seed)
    n_starts = min(d.shape[1] for d in success.values())
    ends_s, ends_r, worst = [], [], []
    for _ in range(settings.studies):
        rows = {a: rng.integers(0, len(d), seeds) for a, d in success.items()}
        s = shared_start_bootstrap(
            {a: d[rows[a]] for a, d in success.items()}, rng, settings.replicates, 0.90
        )
        r = shared_start_bootstrap(
            {a: d[rows[a]] for a, d in returns.items()}, rng, settings.replicates, 0.90
        )
        ends_s.append(_endpoint(s))
        ends_r.append(_endpoint(r))
        worst.append(max(-float(d[rows[a]].mean(axis=1).min()) for a, d in success.items()))
    q = settings.quantile
    one_start = 1.0 / n_starts
    margins = Margins(
        success_margin=_round_up(max(float(np.quantile(ends_s, q)), one_start), 3),
        return_margin=_round_up(max(float(np.quantile(ends_r, q)), 0.01), 2),
        unit_loss=_round_up(max(float(np.quantile(worst, q)), one_start), 3),
    )
    units = sum(len(d) for d in success.values())
    detail = {
        "calibration/units": float(units),
        "calibration/studies": float(settings.studies),
        "calibration/seeds_per_arena": float(seeds),
        "calibration/success_end_median": float(np.median(ends_s)),
        "calibration/success_end_q": float(np.quantile(ends_s, q)),
        "calibration/return_end_median": float(np.median(ends_r)),
        "calibration/return_end_q": float(np.quantile(ends_r, q)),
        "calibration/worst_unit_loss_q": float(np.quantile(worst, q)),
        "calibration/floor_d_success": float(np.mean([d.mean() for d in success.values()])),
        "calibration/floor_d_return": float(np.mean([d.mean() for d in returns.values()])),
    }
    return margins, detail
