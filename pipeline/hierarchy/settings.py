"""``conf/hierarchy.yaml``: what the hierarchy measures, on which artefacts, at what budget."""

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from pipeline.core.config import CONF_DIR, known_options, load_settings_file

#: Every learner: name -> (how its high level is updated, whose policies its options run);
#: the flat ones -> (None, the agent the train stage runs).
LEARNERS: dict[str, tuple[str | None, str]] = {
    "options": ("smdp", "retrain"),
    "options_intra": ("intra", "retrain"),
    "options_pi_m": ("smdp", "train"),
    "flat_qlearning": (None, "qlearning"),
    "flat_dqn": (None, "dqn"),
}
#: The pseudo-learner of the zero-shot runs: every pi_M of the study as it is
#: (``zero_shot/<skill arena>``).
ZERO_SHOT = "zero_shot"


def study_policies(names: Sequence[str]) -> set[str]:
    """The study's policies (``train``: pi_M, ``retrain``: pi_M') the runs of ``names`` read."""
    return {
        "train" if name.startswith(ZERO_SHOT) else LEARNERS[name][1]
        for name in names
        if name.startswith(ZERO_SHOT) or LEARNERS[name][0] is not None
    }


@dataclass
class Eval:
    """The default layout's final evaluation starts."""

    seed: int
    episodes: int


@dataclass
class Bootstrap:
    """The seed bootstrap of every CI."""

    replicates: int
    level: float
    seed: int


@dataclass
class HierarchySettings:
    """``conf/hierarchy.yaml`` (its comments say what each key is)."""

    study_dir: str
    out_dir: str
    report_dir: str
    logs: str
    arena: str
    suite: str
    skill: str
    skill_arenas: list[str]
    rule: str
    cap: int
    study_seeds: list[int]
    seeds: list[int]
    learners: list[str]
    budget: int
    eval_every: int
    validation: int
    threshold: float
    eval: Eval
    jobs: int
    stage_args: list[str] = field(default_factory=list)
    bootstrap: Bootstrap = field(default_factory=lambda: Bootstrap(4000, 0.9, 0))
    tracking: str = "local"
    experiment: str = "urf-hierarchy"
    size: str = "full"
    sizes: dict[str, dict[str, Any]] = field(default_factory=dict)

    def check(self) -> None:
        """Refuse an unknown arena, suite, skill, learner or rule, or bad sizes (one line).

        Raises:
            ValueError: naming the key and what it may be.

        """
        for group, names in (
            ("arena", [self.arena, *self.skill_arenas]),
            ("suite", [self.suite]),
            ("skill", [self.skill]),
        ):
            known = known_options(group)
            bad = [n for n in names if n not in known]
            if bad:
                raise ValueError(
                    f"unknown {group} {bad[0]!r}: conf/{group}/ has {', '.join(known)}"
                )
        bad = [n for n in self.learners if n not in LEARNERS]
        if bad:
            raise ValueError(f"unknown learner {bad[0]!r}: learners are {', '.join(LEARNERS)}")
        if self.rule not in ("paper", "exit_value"):
            raise ValueError(f"rule must be paper or exit_value (the study's), got {self.rule!r}")
        if len(set(self.seeds)) != len(self.seeds) or not self.seeds or not self.study_seeds:
            raise ValueError("seeds and study_seeds must be non-empty, seeds distinct")
        if self.budget < 1 or not 0 < self.eval_every <= self.budget or self.cap < 1:
            raise ValueError("budget >= 1, 0 < eval_every <= budget and cap >= 1 needed")
        if self.validation < 1 or self.eval.episodes < 1:
            raise ValueError("validation >= 1 and eval.episodes >= 1 starts needed")
        if self.jobs < 1:
            raise ValueError("jobs must be >= 1")
        if self.tracking not in known_options("tracking"):
            known = ", ".join(known_options("tracking"))
            raise ValueError(f"unknown tracking {self.tracking!r}: conf/tracking/ has {known}")

    def study_seed(self, seed: int) -> int:
        """The study seed whose options the learner of ``seed`` runs."""
        return self.study_seeds[seed % len(self.study_seeds)]

    def run_dir(self, learner: str, seed: int) -> Path:
        """One learner run's directory."""
        return Path(self.out_dir) / learner / f"seed{seed}"


def size_overrides(path: Path, overrides: Sequence[str]) -> list[str]:
    """``overrides`` with the keys of the chosen size (``size=``, else the file's) first.

    A size is a named set of values on top of the file (``sizes.<size>``); the other
    ``KEY=VALUE`` overrides win over it.

    Raises:
        ValueError: for a size the file does not name.

    """
    file = OmegaConf.to_container(OmegaConf.load(path))
    chosen = file.get("size", "full")
    for item in overrides:
        key, _, value = item.partition("=")
        if key == "size":
            chosen = value
    table = file.get("sizes") or {}
    if chosen not in table:
        raise ValueError(f"unknown size {chosen!r}: {path.name} has sizes {', '.join(table)}")
    dotted = [f"{k}={json.dumps(v)}" for k, v in _flatten(table[chosen] or {}).items()]
    return [*dotted, *overrides]


def _flatten(node: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in node.items():
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def load_settings(
    path: Path = CONF_DIR / "hierarchy.yaml", overrides: Sequence[str] = ()
) -> HierarchySettings:
    """``conf/hierarchy.yaml`` at its size, dotted ``KEY=VALUE`` overrides on top, checked."""
    return load_settings_file(HierarchySettings, path, size_overrides(path, overrides))
