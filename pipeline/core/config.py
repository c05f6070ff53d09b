"""Where the Hydra config tree lives, its resolvers, loading one group file, and YAML checks.

Importing this module registers the config's resolvers: ``${urf.out_dir:<path>}`` (a
stage's default ``out_dir``, :func:`default_out_dir`), ``${urf.staging:<out_dir>}``
(Hydra's run directory, where the stage stages ``out_dir``: :func:`run_dir`),
and the study's own, which read ``conf/study.yaml`` for the sweeps of ``conf/study_jobs/``:
``${urf.study:<key>}`` (a list of it as a sweep, :func:`study_sweep`) and
``${urf.floor:<seed>}`` (the noise-floor seed of a Hypothesis 2 unit, :func:`unit_floor`).
"""

import json
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import yaml
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from pipeline.core.paths import RUNS
from pipeline.core.staging import check_writable, make_stage_dir, staging_dir

#: The project's Hydra config tree (``conf/`` at the repository root).
CONF_DIR = Path(__file__).resolve().parents[2] / "conf"


def default_out_dir(path: str) -> str:
    """A stage's default ``out_dir``: ``runs/<path>``, in a multirun inside the job's directory.

    In a Hydra multirun every job gets ``<hydra.sweep.dir>/<hydra.sweep.subdir>/<path>``, so
    jobs that differ only in an override (``agent.gamma=0.9,0.95``) never share a directory.
    A stage's own ``out_dir`` never defaults to the study's ``artifacts/``: ``dvc.yaml``
    names those explicitly.
    """
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if HydraConfig.initialized():
        hc = HydraConfig.get()
        if hc.mode == RunMode.MULTIRUN:
            return os.path.join(str(hc.sweep.dir), str(hc.sweep.subdir), path)
    return str(RUNS / path)


def run_dir(out_dir: str) -> str:
    """Hydra's run directory of a stage into ``out_dir``: its staging directory, made now.

    Made here with its mark (:func:`pipeline.core.staging.make_stage_dir`), before Hydra
    writes its ``.hydra/`` record and log into it, so that no kill leaves it holding files
    and no mark. An ``out_dir`` that names no directory of its own, or beside which this
    process cannot write (:func:`~pipeline.core.staging.check_writable`), is refused first.
    Hydra resolves this in its ``run_job``, where an exception is a traceback: a refusal
    (``ValueError``) ends the process with one line instead (``SystemExit``).
    """
    try:
        tmp = staging_dir(str(out_dir))
        check_writable(str(out_dir))
        return str(make_stage_dir(tmp))
    except ValueError as e:
        raise SystemExit(f"error: {e}") from None


def _study() -> dict[str, Any]:
    return yaml.safe_load((CONF_DIR / "study.yaml").read_text()) or {}


def study_sweep(key: str) -> str:
    """The values of ``conf/study.yaml``'s list ``key`` as a Hydra sweep: ``"0,1,2"``.

    ``units.seed`` gives the seeds of the Hypothesis 2 units. Raises ``ValueError`` (one
    line, naming the key) when the list is missing or empty, or names a value twice (its two
    jobs would write one ``out_dir``).
    """
    head, _, field = key.partition(".")
    values = _study().get(head)
    if not isinstance(values, list) or not values:
        raise ValueError(f"conf/study.yaml: `{head}` must be a non-empty list")
    if field and not all(isinstance(v, dict) and field in v for v in values):
        raise ValueError(f"conf/study.yaml: every entry of `{head}` needs a `{field}`")
    swept = [str(v[field] if field else v) for v in values]
    twice = next((v for i, v in enumerate(swept) if v in swept[:i]), None)
    if twice is not None:
        raise ValueError(
            f"conf/study.yaml: `{head}` lists {f'{field} ' if field else ''}{twice} twice, which "
            "would run two jobs into one out_dir: list each once"
        )
    return ",".join(swept)


def study_jobs_problem(argv: Sequence[str]) -> str | None:
    """What keeps ``+study_jobs=<stage>`` on a command line from sweeping, as one line.

    The sweep's values are resolved by Hydra's sweeper before any job starts, where an
    error in a resolver is a traceback; this checks the lists of ``conf/study.yaml`` that
    ``conf/study_jobs/<stage>.yaml`` reads first. None if there is no such override or
    every list is usable.
    """
    names = [a.split("=", 1)[1] for a in argv if a.startswith("+study_jobs=")]
    try:
        for name in names:
            sweep = json.dumps(load_group("study_jobs", name))  # an unknown name: ValueError
            for key in re.findall(r"\$\{urf\.study:([\w.]+)\}", sweep):
                study_sweep(key)
    except ValueError as e:
        return str(e)
    return None


def unit_floor(seed: int) -> int:
    """The noise-floor seed of the Hypothesis 2 unit of ``seed`` (``conf/study.yaml: units``)."""
    floors = [u["floor"] for u in _study().get("units") or [] if u["seed"] == seed]
    if len(floors) != 1:
        raise ValueError(f"conf/study.yaml: `units` must have one entry with seed {seed}")
    return int(floors[0])


def _register_resolvers() -> None:
    OmegaConf.register_new_resolver("urf.out_dir", default_out_dir, replace=True)
    OmegaConf.register_new_resolver("urf.staging", run_dir, replace=True)
    OmegaConf.register_new_resolver("urf.study", study_sweep, replace=True)
    OmegaConf.register_new_resolver("urf.floor", unit_floor, replace=True)


_register_resolvers()


def known_options(group: str) -> list[str]:
    """Names of the YAML files in config group ``group`` (e.g. the known arenas)."""
    return sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))


def load_group(group: str, name: str) -> dict[str, Any]:
    """Load ``conf/<group>/<name>.yaml`` as a plain dict.

    Raises:
        ValueError: if there is no such file; the message lists the known names.

    """
    path = CONF_DIR / group / f"{name}.yaml"
    if not path.is_file():
        if not CONF_DIR.is_dir():
            raise ValueError(
                f"config tree {CONF_DIR} not found: install the project in editable mode "
                "from its repository (pip install -e .)"
            )
        raise ValueError(f"unknown {group} {name!r}; known: {', '.join(known_options(group))}")
    with path.open() as f:
        spec = yaml.safe_load(f)
    spec.pop("defaults", None)  # Hydra's defaults list (schemas), not a value
    return spec


def load_settings_file(schema: type, path: Path, overrides: Sequence[str] = ()) -> Any:
    """A command's settings file typed by the dataclass ``schema``, dotted ``KEY=VALUE`` on top.

    The result's ``check()`` refuses bad values (one-line ``ValueError``).
    """
    node = OmegaConf.merge(
        OmegaConf.structured(schema), OmegaConf.load(path), OmegaConf.from_dotlist(list(overrides))
    )
    settings: Any = OmegaConf.to_object(node)
    settings.check()
    return settings


def container(node: Any) -> Any:
    """A resolved plain-Python copy of a config node."""
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


def structured(schema: type, node: Any, prefix: str = "agent") -> Any:
    """``node`` (a mapping or config node) validated against the dataclass ``schema``.

    Types and keys are checked by OmegaConf, value ranges by the dataclass's
    ``__post_init__``; the result is an instance of ``schema``.

    Raises:
        ValueError: naming the key (``<prefix>.<key>``).

    """
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), container(node))
        return OmegaConf.to_object(merged)
    except OmegaConfBaseException as e:
        key = getattr(e, "full_key", None)
        where = f"{prefix}.{key}" if key else prefix
        raise ValueError(f"{where}: {str(e).splitlines()[0]}") from None


def config_dirs(argv: Sequence[str]) -> list[Path]:
    """:data:`CONF_DIR` and the config directories a Hydra command line adds to it.

    Those are ``--config-dir DIR`` (``-cd``, ``--config-dir=DIR``) and the ``file://``
    entries of ``hydra.searchpath=[...]``.
    """
    dirs = [CONF_DIR]
    for i, arg in enumerate(argv):
        if arg in ("--config-dir", "-cd") and i + 1 < len(argv):
            dirs.append(Path(argv[i + 1]))
        elif arg.startswith("--config-dir="):
            dirs.append(Path(arg.split("=", 1)[1]))
        elif arg.lstrip("+").startswith("hydra.searchpath="):
            entries = arg.split("=", 1)[1].strip("[]").split(",")
            dirs += [Path(e.strip()[len("file://") :]) for e in entries if "file://" in e]
    return dirs


def malformed_yaml(dirs: Iterable[Path]) -> str | None:
    """The first YAML file under ``dirs`` that does not parse, as one line; None if all do."""
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    for root in dirs:
        for path in sorted(Path(root).rglob("*.yaml")):
            try:
                yaml.load(path.read_text(), Loader=loader)  # noqa: S506 (a safe loader)
            except yaml.YAMLError as e:
                mark = getattr(e, "problem_mark", None)
                where = f" line {mark.line + 1}, column {mark.column + 1}:" if mark else ""
                problem = getattr(e, "problem", None) or str(e).splitlines()[0]
                return f"{path}:{where} malformed YAML ({problem}); fix the file"
    return None
