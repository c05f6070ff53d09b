"""The Hypothesis 2 verdict of one agent x exit rule over the study's units (pure).

A *unit* is arena x seed (for one agent): pi_M of that seed, its pi_M' per rule, and the
noise floor (pi_M of another seed used inside the skill). PASS when all criteria hold
(thresholds: :class:`Thresholds`, ``verdict`` of ``conf/verify.yaml``; the equivalence
margins of (d) per agent, :class:`Margins`, calibrated on the noise floor of seeds that are
not the study's: :mod:`pipeline.skills.h2.calibration`):

* **a** (agents with an exact model): exact-model ``exit_value`` agreement reaches
  ``exact_agreement`` on every unit: the M' construction is coded right;
* **b**: the IQM over units of ``a1(pi_M') - a1(floor)`` has its 95 % stratified-bootstrap
  lower bound >= ``a1_margin``, and the mean ``a1`` of every arena is >= ``a1_min``;
* **c**: in every arena the mean ``t5`` is at most the floor's + ``t5_margin``;
* **d** (equivalence, TOST at 5 % each side): the 90 % CI of the pooled paired difference
  of success (composite - pi_M) lies within ``+-success_margin`` and that of the
  discounted return within ``+-return_margin``; no unit loses more than ``unit_loss``.
  All seeds of an arena are measured on the same paired starts, so the CIs resample the
  seeds and, once for all of them, the starts
  (:func:`~pipeline.core.stats.shared_start_bootstrap`).
"""

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from pipeline.core.stats import shared_start_bootstrap, stratified_bootstrap_iqm

CRITERIA = ("a", "b", "c", "d")


@dataclass
class Margins:  # not frozen: it is also the schema of its config block
    """The equivalence margins of criterion (d) for one agent (``verdict.margins.<agent>``)."""

    success_margin: float
    return_margin: float
    unit_loss: float

    def __post_init__(self) -> None:
        if min(self.success_margin, self.return_margin, self.unit_loss) < 0:
            raise ValueError("verdict margins must be >= 0")


@dataclass
class Thresholds:  # not frozen: it is also the schema of its config block
    """``verdict`` of ``conf/verify.yaml``."""

    exact_agreement: float
    a1_margin: float
    a1_min: float
    t5_margin: float
    margins: dict[str, Margins]
    replicates: int
    seed: int

    def for_agent(self, agent: str) -> Margins:
        """The margins of (d) for ``agent``.

        Raises:
            ValueError: for an agent without calibrated margins (naming the fix).

        """
        if agent not in self.margins:
            raise ValueError(
                f"conf/verify.yaml has no verdict.margins.{agent}: calibrate them "
                "(python -m pipeline.stages.factors factors=[calibrate]) and write them there"
            )
        m = self.margins[agent]
        return m if isinstance(m, Margins) else Margins(**m)


@dataclass(frozen=True)
class Unit:
    """One arena x seed: the measures of pi_M' of one rule and of the floor.

    ``exact`` is the exact-model ``exit_value`` agreement (None without an exact model);
    ``d_success`` / ``d_return`` are per-start differences composite - pi_M.
    """

    arena: str
    seed: int
    a1: float
    a1_floor: float
    t5: float
    t5_floor: float
    d_success: np.ndarray
    d_return: np.ndarray
    exact: float | None = None


@dataclass
class Verdict:
    """The outcome: ``verdict`` ("pass"/"fail"), the failed criteria and the numbers."""

    verdict: str
    failed: list[str]
    arenas: dict[str, dict[str, float]] = field(default_factory=dict)
    pooled: dict[str, float] = field(default_factory=dict)


def _by_arena(units: list[Unit]) -> dict[str, list[Unit]]:
    groups: dict[str, list[Unit]] = defaultdict(list)
    for u in units:
        groups[u.arena].append(u)
    return dict(groups)


def shared_starts(units: list[Unit], key: str) -> np.ndarray:
    """``(seeds, starts)`` of the per-start differences ``key`` of one arena's units.

    Raises:
        ValueError: if the units were not measured on the same number of starts.

    """
    lengths = {len(getattr(u, key)) for u in units}
    if len(lengths) != 1:
        raise ValueError(
            f"the units of {units[0].arena} have {sorted(lengths)} paired starts: every seed "
            "of an arena must be measured on the same starts (rerun verify with one h2.starts)"
        )
    return np.stack([np.asarray(getattr(u, key), dtype=np.float64) for u in units])


def decide(units: list[Unit], th: Thresholds, margins: Margins) -> Verdict:
    """The verdict of ``units`` with the (d) ``margins`` of their agent (module docstring).

    Raises:
        ValueError: without units, or for units of an arena on different starts.

    """
    if not units:
        raise ValueError("no Hypothesis 2 unit to judge")
    rng = np.random.default_rng(th.seed)
    arenas = _by_arena(units)
    exact = [u.exact for u in units if u.exact is not None]
    gap = {a: np.array([u.a1 - u.a1_floor for u in us]) for a, us in arenas.items()}
    iqm, iqm_lo, iqm_hi = stratified_bootstrap_iqm(gap, rng, th.replicates, 0.95)
    succ = shared_start_bootstrap(
        {a: shared_starts(us, "d_success") for a, us in arenas.items()}, rng, th.replicates, 0.90
    )
    ret = shared_start_bootstrap(
        {a: shared_starts(us, "d_return") for a, us in arenas.items()}, rng, th.replicates, 0.90
    )
    table = {a: arena_row(us, rng, th.replicates) for a, us in arenas.items()}
    worst = min(float(u.d_success.mean()) for u in units)
    ok = {
        "a": all(e >= th.exact_agreement for e in exact),
        "b": iqm_lo >= th.a1_margin and all(r["a1"] >= th.a1_min for r in table.values()),
        "c": all(r["t5"] <= r["t5_floor"] + th.t5_margin for r in table.values()),
        "d": equivalent(succ, ret, worst, margins),
    }
    failed = [c for c in CRITERIA if not ok[c]]
    pooled = {
        **with_ci("a1_gap_iqm", (iqm, iqm_lo, iqm_hi)),
        **with_ci("d_success", succ),
        **with_ci("d_return", ret),
        "worst_unit_d_success": worst,
        "exact_min": min(exact) if exact else float("nan"),
        "units": float(len(units)),
    }
    return Verdict("fail" if failed else "pass", failed, table, pooled)


def equivalent(
    succ: tuple[float, float, float],
    ret: tuple[float, float, float],
    worst: float,
    margins: Margins,
) -> bool:
    """Criterion (d): both 90 % CIs inside their margins, no unit losing more than allowed."""
    return (
        -margins.success_margin <= succ[1]
        and succ[2] <= margins.success_margin
        and -margins.return_margin <= ret[1]
        and ret[2] <= margins.return_margin
        and worst >= -margins.unit_loss
    )


def arena_row(units: list[Unit], rng: np.random.Generator, replicates: int) -> dict[str, float]:
    """Per arena: mean a1, t5 (and the floor's) over seeds, paired differences with 90 % CIs."""
    succ = shared_start_bootstrap({"x": shared_starts(units, "d_success")}, rng, replicates, 0.90)
    ret = shared_start_bootstrap({"x": shared_starts(units, "d_return")}, rng, replicates, 0.90)
    return {
        "a1": float(np.mean([u.a1 for u in units])),
        "a1_floor": float(np.mean([u.a1_floor for u in units])),
        "t5": float(np.mean([u.t5 for u in units])),
        "t5_floor": float(np.mean([u.t5_floor for u in units])),
        **with_ci("d_success", succ),
        **with_ci("d_return", ret),
        "seeds": float(len(units)),
    }


def with_ci(name: str, stat: tuple[float, float, float]) -> dict[str, float]:
    """``{name: point, name_lo: lo, name_hi: hi}`` of a ``(point, lo, hi)`` statistic."""
    return {name: stat[0], f"{name}_lo": stat[1], f"{name}_hi": stat[2]}
