"""The partial order over environments for one task (reach the light), from transfer (pure).

Environment A is **at least as good a teacher as** B, ``A ⪰ B``, when the policy trained in
A succeeds in B no worse than B's own policy. The evidence is the transfer stage's
per-start successes ``success[trained_in][evaluated_in]``: one boolean array per training
seed, every policy run from the same fixed starts of each arena. For the pair (A, B):

* per seed ``k``, the per-start paired difference ``success(pi_A^k in B) - success(pi_B^k
  in B)`` (seed k of A against seed k of B: the training seeds are independent, the pairing
  by index is a convention);
* ``d``, its mean, and a ``confidence`` percentile CI from
  :func:`~pipeline.core.stats.hierarchical_bootstrap` (seeds resampled, then each chosen
  seed's starts);
* ``A ⪰ B`` when the CI's lower bound is >= ``-margin``: a non-inferiority test at
  ``(1 - confidence) / 2`` one-sided. ``A ~ B`` (equivalent) when it holds both ways,
  *incomparable* when neither.

What the design can detect. ``margin`` is the loss of success in B that still counts as
"no worse": with 0.05, a teacher whose policy fails in B on 5 % more starts than B's own
is still at least as good. ``confidence`` sets how sure the lower bound must be: at 0.9
the verdict ``A ⪰ B`` is wrong at most about 5 % of the time when the true loss exceeds the
margin. The CI must fit inside the margin, so the design only declares ``A ⪰ B`` when the
true loss is below the margin by about the CI's half-width. With n starts and k seeds,
policies that disagree on a share p of the starts give a half-width of about
``z * sqrt(p / (n k))`` from the starts alone (z = 1.64 at 0.9): 0.02 for p = 0.1, n = 200,
k = 3. Seed-to-seed spread adds to it, and with 3 seeds the bootstrap has only 10 distinct
seed resamples, so the interval understates it. Hence *not* ``A ⪰ B`` does not show that A
is worse: it may also mean the data cannot tell, and an incomparable pair may be one that
more starts or seeds would order. A larger margin or a lower confidence declares more pairs
ordered or equivalent; a smaller margin or a higher confidence declares fewer.

The measured relation need not be transitive. The order reported is its transitive
closure: the classes are the sets of arenas that reach each other through measured ``⪰``
steps, and the Hasse diagram is the transitive reduction of the strict order between the
classes. A pair ordered only through the closure is listed as ``implied``.
"""

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from pipeline.core.stats import hierarchical_bootstrap

#: ``success[trained_in][evaluated_in]``: one per-start boolean array per training seed.
Successes = Mapping[str, Mapping[str, Sequence[np.ndarray]]]


@dataclass
class OrderSettings:  # not frozen: it is also the schema of its config block
    """``order`` of ``conf/transfer.yaml``."""

    margin: float = 0.05
    confidence: float = 0.9
    replicates: int = 2000
    seed: int = 0

    def __post_init__(self) -> None:
        if not 0 <= self.margin < 1:
            raise ValueError(f"order.margin must be in [0, 1), got {self.margin}")
        if not 0 < self.confidence < 1:
            raise ValueError(f"order.confidence must be in (0, 1), got {self.confidence}")
        if self.replicates < 100:
            raise ValueError(f"order.replicates must be >= 100, got {self.replicates}")
        if self.seed < 0:
            raise ValueError(f"order.seed must be >= 0, got {self.seed}")


@dataclass(frozen=True)
class Comparison:
    """Does the policy trained in ``teacher`` do as well in ``arena`` as ``arena``'s own?"""

    teacher: str
    arena: str
    d: float  # mean paired difference of success, teacher's policy - arena's own
    lo: float
    hi: float
    at_least: bool  # teacher ⪰ arena: lo >= -margin


@dataclass
class Order:
    """The order over ``arenas``: every ordered pair, the classes and the Hasse edges."""

    arenas: list[str]
    margin: float
    confidence: float
    seeds: int
    comparisons: list[Comparison]
    classes: list[list[str]]
    hasse: list[tuple[int, int]]  # (upper class, lower class), indices into classes
    incomparable: list[tuple[str, str]]
    implied: list[tuple[str, str]] = field(default_factory=list)  # (A, B): A ⪰ B by closure only

    def comparison(self, teacher: str, arena: str) -> Comparison:
        """The measured comparison of ``teacher`` in ``arena``."""
        return next(c for c in self.comparisons if (c.teacher, c.arena) == (teacher, arena))

    def verdict(self, a: str, b: str) -> str:
        """The measured verdict of the pair: ``A ⪰ B``, ``B ⪰ A``, ``A ~ B`` or incomparable."""
        ab, ba = self.comparison(a, b).at_least, self.comparison(b, a).at_least
        if ab and ba:
            return f"{a} ~ {b}"
        if ab or ba:
            return f"{a} ⪰ {b}" if ab else f"{b} ⪰ {a}"
        return "incomparable"

    def to_json(self) -> dict:
        """``order.json``'s record of one agent."""
        pairs = [
            {"arenas": [a, b], "verdict": self.verdict(a, b),
             f"{a} in {b}": asdict(self.comparison(a, b)),
             f"{b} in {a}": asdict(self.comparison(b, a))}
            for i, a in enumerate(self.arenas)
            for b in self.arenas[i + 1 :]
        ]  # fmt: skip
        return {
            "arenas": self.arenas,
            "margin": self.margin,
            "confidence": self.confidence,
            "seeds": self.seeds,
            "comparisons": [asdict(c) for c in self.comparisons],
            "pairs": pairs,
            "classes": self.classes,
            "hasse": [{"upper": self.classes[u], "lower": self.classes[v]} for u, v in self.hasse],
            "incomparable": [list(p) for p in self.incomparable],
            "implied": [list(p) for p in self.implied],
        }


def ordered_arenas(success: Successes) -> list[str]:
    """The arenas with a policy of their own, checked: same seeds and starts everywhere.

    Raises:
        ValueError: naming an arena without its own evaluation, a seed count that differs,
            or starts that differ in number between policies in one arena.

    """
    arenas = list(success)
    if not arenas:
        raise ValueError("no trained policy to order: the transfer matrix is empty")
    seeds = len(success[arenas[0]].get(arenas[0], ()))
    for a in arenas:
        for b in arenas:
            if b not in success[a]:
                raise ValueError(f"the policy trained in {a} was not evaluated in {b}")
            runs = success[a][b]
            if len(runs) != seeds or seeds == 0:
                raise ValueError(
                    f"{a} in {b} has {len(runs)} seeds, {arenas[0]} in itself {seeds}: "
                    "evaluate every seed of every policy"
                )
            sizes = {len(r) for r in [*runs, *success[b][b]]}
            if len(sizes) != 1:
                raise ValueError(f"{a} in {b}: the starts differ from {b}'s own ({sizes})")
    return arenas


def compare(
    success: Successes, teacher: str, arena: str, settings: OrderSettings, rng: np.random.Generator
) -> Comparison:
    """The paired comparison of ``teacher``'s policy with ``arena``'s own, in ``arena``."""
    diffs = [
        np.asarray(t, np.float64) - np.asarray(o, np.float64)
        for t, o in zip(success[teacher][arena], success[arena][arena], strict=True)
    ]
    d, lo, hi = hierarchical_bootstrap(
        {arena: diffs}, rng, settings.replicates, settings.confidence
    )
    return Comparison(teacher, arena, d, lo, hi, lo >= -settings.margin)


def closure(relation: np.ndarray) -> np.ndarray:
    """The reflexive and transitive closure of a boolean relation (n, n)."""
    reach = np.asarray(relation, bool) | np.eye(len(relation), dtype=bool)
    for k in range(len(reach)):
        reach |= reach[:, [k]] & reach[[k], :]
    return reach


def hasse_edges(above: np.ndarray) -> list[tuple[int, int]]:
    """The transitive reduction of a strict order ``above[i, j]`` (i above j): its covers."""
    n = len(above)
    return [
        (i, j)
        for i in range(n)
        for j in range(n)
        if above[i, j] and not any(above[i, k] and above[k, j] for k in range(n))
    ]


def levels(count: int, hasse: Sequence[tuple[int, int]]) -> list[int]:
    """Each class's row in the Hasse diagram: 0 at the top, below every class above it."""
    level = [0] * count
    for _ in range(count):  # longest path from a top class; a DAG settles within count passes
        for upper, lower in hasse:
            level[lower] = max(level[lower], level[upper] + 1)
    return level


def partial_order(success: Successes, settings: OrderSettings) -> Order:
    """Every ordered pair compared, the classes, the Hasse edges (module docstring).

    Classes keep the order of ``success``'s arenas (by their first member).
    """
    arenas = ordered_arenas(success)
    rng = np.random.default_rng(settings.seed)
    comparisons = [compare(success, a, b, settings, rng) for a in arenas for b in arenas if a != b]
    index = {a: i for i, a in enumerate(arenas)}
    measured = np.zeros((len(arenas),) * 2, bool)
    for c in comparisons:
        measured[index[c.teacher], index[c.arena]] = c.at_least
    reach = closure(measured)
    members: list[list[int]] = []
    for i in range(len(arenas)):
        if not any(reach[i, m[0]] and reach[m[0], i] for m in members):
            members.append([j for j in range(len(arenas)) if reach[i, j] and reach[j, i]])
    above = np.array(
        [[reach[m[0], n[0]] and not reach[n[0], m[0]] for n in members] for m in members], bool
    ).reshape(len(members), len(members))
    names = [[arenas[j] for j in m] for m in members]
    return Order(
        arenas=arenas,
        margin=settings.margin,
        confidence=settings.confidence,
        seeds=len(success[arenas[0]][arenas[0]]),
        comparisons=comparisons,
        classes=names,
        hasse=hasse_edges(above),
        incomparable=[
            (a, b)
            for i, a in enumerate(arenas)
            for b in arenas[i + 1 :]
            if not reach[i, index[b]] and not reach[index[b], i]
        ],
        implied=[
            (a, b)
            for a in arenas
            for b in arenas
            if a != b and reach[index[a], index[b]] and not measured[index[a], index[b]]
        ],
    )
