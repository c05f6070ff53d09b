"""``conf/factors.yaml``: which factors run, on which units, with which changes."""

from dataclasses import dataclass, field
from pathlib import Path

from pipeline.core.config import CONF_DIR, known_options, load_settings_file

#: Every factor, in the order they run (calibrate first: its margins judge the others).
FACTORS = ("calibrate", "commit", "oracle_rf", "budget4", "resolution", "return_to_go", "distance")


@dataclass
class Commit:
    """``commit``: the committed handover's hold and the window that classifies failures."""

    hold: int
    window: int


@dataclass
class Budget:
    """``budget4``: the rules retrained with the larger budget, and each agent's overrides."""

    rules: list[str]
    overrides: dict[str, list[str]]


@dataclass
class Seeds:
    """``return_to_go``: the units' training seeds."""

    seeds: list[int]


@dataclass
class Distance:
    """``distance``: the rules measured, and the bootstrap of the Spearman CI."""

    rules: list[str]
    replicates: int
    seed: int


@dataclass
class FactorsSettings:
    """``conf/factors.yaml`` (its comments say what each key is)."""

    study_dir: str
    out_dir: str
    report_dir: str
    factors: list[str]
    arenas: list[str]
    agents: list[str]
    seeds: list[int]
    rules: list[str]
    skill: str
    experiment: str
    jobs: int
    stage_args: list[str]
    commit: Commit
    budget4: Budget = field(default_factory=lambda: Budget([], {}))
    resolution: dict[str, list[str]] = field(default_factory=dict)
    return_to_go: Seeds = field(default_factory=lambda: Seeds([0, 1, 2]))
    distance: Distance = field(default_factory=lambda: Distance([], 1, 0))

    def check(self) -> None:
        """Refuse an unknown factor, arena or agent, or too few seeds (one line each).

        Raises:
            ValueError: naming the problem and the fix.

        """
        for name in self.factors:
            if name not in FACTORS:
                raise ValueError(f"unknown factor {name!r}: factors are {', '.join(FACTORS)}")
        for group, names in (("arena", self.arenas), ("agent", self.agents)):
            known = known_options(group)
            bad = [n for n in names if n not in known]
            if bad:
                raise ValueError(
                    f"unknown {group} {bad[0]!r}: conf/{group}/ has {', '.join(known)}"
                )
        for what, seeds in (("seeds", self.seeds), ("return_to_go.seeds", self.return_to_go.seeds)):
            if len(set(seeds)) < 2 or len(set(seeds)) != len(seeds):
                raise ValueError(
                    f"{what} needs two or more distinct seeds (a floor is another seed)"
                )
        if self.jobs < 1:
            raise ValueError("jobs must be >= 1")

    @property
    def study(self) -> Path:
        """The study's artefacts."""
        return Path(self.study_dir)

    def root(self, factor: str) -> Path:
        """The artefacts of one factor (the study's layout inside)."""
        return Path(self.out_dir) / factor

    @property
    def extra_seeds(self) -> Path:
        """Where seeds that the study lacks are trained (calibration, return_to_go)."""
        return Path(self.out_dir) / "seeds"


def load_settings(
    path: Path = CONF_DIR / "factors.yaml", overrides: list[str] = ()
) -> FactorsSettings:
    """``conf/factors.yaml`` with dotted ``KEY=VALUE`` overrides, typed and checked."""
    return load_settings_file(FactorsSettings, path, overrides)
