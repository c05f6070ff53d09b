"""Hydra entry points, one per pipeline stage (``python -m pipeline.stages.<name>``).

Every stage job has the same life (docs/running.md, "Outputs"):

* :func:`run_or_exit` turns a bad input into one line and SIGTERM into an orderly stop
  (:class:`Terminated`: ``finally`` blocks run, the MLflow run ends KILLED, as on Ctrl-C);
* :func:`tracked_stage` runs the stage inside one MLflow run, writing into a staging
  directory beside ``out_dir`` (Hydra's run directory, with its ``.hydra/`` record and log)
  that is swapped in whole when the stage has finished; ``out_dir`` is therefore always
  the complete previous result or the complete new one, and what MLflow logs comes from
  it. An agent's resumable state goes to :func:`~pipeline.core.staging.checkpoint_dir`, beside
  ``out_dir`` too.
"""

import contextlib
import copy
import logging
import shutil
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any, TypeVar

import hydra
from hydra.errors import CompactHydraException
from omegaconf import DictConfig, OmegaConf

from pipeline.core.config import (  # also registers the resolvers
    config_dirs,
    malformed_yaml,
    study_jobs_problem,
)
from pipeline.core.staging import remove_checkpoint, staging, staging_dir, swap_in
from pipeline.runtime.schema import check_values, register
from pipeline.runtime.stage_help import stage_help
from pipeline.runtime.sweep import in_multirun, write_job_failure

T = TypeVar("T")
log = logging.getLogger(__name__)


def stage_main(config_name: str) -> Callable[[Callable[[DictConfig], Any]], Any]:
    """``hydra.main`` of a stage in ``pipeline/stages/`` on ``conf/<config_name>.yaml``.

    The config schemas are stored in Hydra's ConfigStore first
    (:func:`~pipeline.runtime.schema.register`): the stage's config is composed against them,
    in this process or in a Ray worker that imports the stage to run one of its jobs.
    """
    register()
    hydra_main = hydra.main(config_path="../../conf", config_name=config_name, version_base="1.3")

    def decorate(fn: Callable[[DictConfig], Any]) -> Any:
        main = hydra_main(fn)
        main.config_name, main.stage_module = config_name, fn.__module__  # for cli's --help
        return main

    return decorate


def cli(main: Callable[[], Any]) -> None:
    """Run a stage's Hydra ``main``; a malformed YAML file in its config tree is one line.

    (Hydra would print the parser's traceback.) So is a ``+study_jobs=`` sweep that
    ``conf/study.yaml`` cannot fill. The files are parsed first, ~10 ms. Then the
    MLflow tracker process starts (:func:`may_track`), before Hydra composes the config.
    ``-h``/``--help`` prints the stage's own help (:mod:`~pipeline.runtime.stage_help`).
    """
    if {"-h", "--help"} & set(sys.argv[1:]):
        stage = sys.modules[main.stage_module]
        name = stage.__spec__.name if stage.__spec__ else stage.__name__
        print(stage_help(name, stage.__doc__ or "", main.config_name))
        return
    problem = malformed_yaml(config_dirs(sys.argv[1:])) or study_jobs_problem(sys.argv[1:])
    if problem:
        sys.exit(f"error: {problem}")
    if may_track(sys.argv[1:]):
        from pipeline.tracking.tracker import prestart

        prestart()
    main()


def may_track(args: list[str]) -> bool:
    """Whether a stage's command line may log to MLflow, so its tracker should start at once.

    Not with ``tracking=off`` or ``tracking.enabled=false``, not in a multirun (its jobs
    may run elsewhere, e.g. in Ray tasks), and not when Hydra only prints (``--cfg``,
    ``--info``, ``--hydra-help``, shell completion). Otherwise tracking is on by default; a config
    that turns it off leaves the spare tracker unused, and it ends with the stage
    (:func:`~pipeline.tracking.tracker.prestart`).
    """
    words = {a.strip().lower().replace(" ", "") for a in args}
    off = {"tracking=off", "tracking.enabled=false", "-m", "--multirun"}
    off |= {"-c", "--cfg", "-i", "--info", "--hydra-help", "-sc", "--shell-completion"}
    return not words & off


class JobFailed(CompactHydraException):
    """A multirun job that refused its input.

    Hydra records the job FAILED, runs the other jobs, and prints this line at the end.
    """


class Terminated(SystemExit):
    """Raised in the main thread on SIGTERM: the process exits with status 128 + signal."""

    def __init__(self, signum: int) -> None:
        super().__init__(128 + signum)
        self.signum = signum

    def __str__(self) -> str:
        return f"terminated by {signal.Signals(self.signum).name}"


@contextmanager
def sigterm_stops() -> Iterator[None]:
    """While the block runs, SIGTERM raises :class:`Terminated` in the main thread.

    Only in the main thread and where nobody else handles SIGTERM: Ray's handler (in a
    Ray worker, and in a driver from ``ray.init`` on) raises ``SystemExit`` too, which also
    ends the MLflow run KILLED. A second SIGTERM kills the process at once, as without this.
    """
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
    ):
        yield
        return

    def stop(signum: int, frame: FrameType | None) -> None:
        signal.signal(signum, signal.SIG_DFL)
        raise Terminated(signum)

    signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        if signal.getsignal(signal.SIGTERM) is stop:  # not replaced meanwhile (ray.init)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


def run_or_exit(run: Callable[[DictConfig], T], cfg: DictConfig) -> T:
    """Run a stage; a bad input (``ValueError``/``FileNotFoundError``) ends it with one line.

    The config's values are checked first (:func:`~pipeline.runtime.schema.check_values`). The
    message is logged and printed as ``error: ...`` and the process exits with status 1;
    a job of a multirun instead notes its failure for the sweep's summary and raises
    :class:`JobFailed`, so that Hydra runs the other jobs and ends with this line.
    SIGTERM stops the stage like Ctrl-C (:func:`sigterm_stops`). However the stage ends,
    this process's staging directory of ``out_dir`` (Hydra's run directory, made before
    the stage could refuse its config) does not outlive it unless it was swapped in.
    """
    try:
        with sigterm_stops():
            check_values(cfg)
            return run(cfg)
    except (ValueError, FileNotFoundError) as e:
        log.error("%s", e)
        if in_multirun():  # the sweep's other jobs still run; its summary lists this one
            write_job_failure(cfg, e)
            raise JobFailed(f"error: {e}") from None
        sys.exit(f"error: {e}")
    except Terminated as e:
        log.warning("%s: stopped", e)
        raise
    finally:
        with contextlib.suppress(Exception):  # an out_dir that does not resolve: nothing staged
            shutil.rmtree(staging_dir(str(cfg.out_dir)), ignore_errors=True)


def run_name(cfg: DictConfig, stage: str) -> str:
    """``<stage>-<arena>-<agent>[-<skill>][-<rule>]-seed<seed>``: the MLflow run name."""
    parts = [stage]
    for key in ("arena", "agent", "skill"):
        node = cfg.get(key)
        if node is not None and "name" in node:
            parts.append(str(node.name))
    if "rule" in cfg:
        parts.append(str(cfg.rule))
    return "-".join(parts) + (f"-seed{cfg.seed}" if "seed" in cfg else "")


def writing_to(cfg: DictConfig, directory: Path) -> DictConfig:
    """A copy of ``cfg`` whose ``out_dir`` is ``directory``."""
    staged = copy.deepcopy(cfg)
    staged.out_dir = str(directory)
    return staged


#: Config keys naming a stage's input directories, and the stage that writes each.
UPSTREAM = {"train_dir": "train", "extract_dir": "extract", "reference_train_dir": "train"}


def upstream_inputs(cfg: DictConfig) -> list[tuple[str, str, str]]:
    """``(key, stage, path)`` of each input directory of the stage, for ``upstream.<key>`` tags.

    E.g. ``upstream.train_dir`` of an extract run is the id of the train run whose
    ``out_dir`` it reads (``upstream.retrain_dirs.<rule>`` for verify); the tracker looks the
    runs up (:meth:`~pipeline.tracking.RunLogger.tag_upstream`), and inputs no finished run
    wrote get no tag.
    """
    wanted = [(key, stage, OmegaConf.select(cfg, key)) for key, stage in UPSTREAM.items()]
    retrain = OmegaConf.select(cfg, "retrain_dirs") or {}
    wanted += [(f"retrain_dirs.{rule}", "retrain", path) for rule, path in retrain.items()]
    return [(key, stage, str(path)) for key, stage, path in wanted if path]


def tracked_stage(
    run: Callable[[DictConfig], T], stage: str, metrics_file: str | None = "metrics.json"
) -> Callable[[DictConfig], T]:
    """``run`` inside one MLflow run (``cfg.tracking``), into a staged ``out_dir``.

    ``run`` gets ``cfg`` with ``out_dir`` pointing at the staging directory
    (:func:`pipeline.core.staging.staging`: an ``out_dir`` that is neither empty nor a stage's
    output, one that is, contains or lies inside one of the stage's inputs
    (:func:`upstream_inputs`), one that another stage is writing, or a directory beside it
    that no stage made, is refused before the MLflow run starts); when it returns, the
    directory is swapped in
    (:func:`pipeline.core.staging.swap_in`), the :func:`~pipeline.core.staging.checkpoint_dir`
    is removed (:func:`~pipeline.core.staging.remove_checkpoint`), and the MLflow run logs the
    final ``out_dir``. The tracking store is checked before ``run`` starts (by
    :func:`~pipeline.tracking.tracked_run`), so a dead server stops the stage before any
    work; the run is tagged ``stage`` (and MLflow's source tags), named by :func:`run_name`
    and described by its headline (:mod:`pipeline.report.headlines`); it names the runs
    that wrote its inputs (:func:`upstream_inputs`). A stage of one agent
    also logs that agent's model (:meth:`~pipeline.agents.base.Agent.log_model`).
    """
    from pipeline.agents import registry
    from pipeline.report.headlines import headline
    from pipeline.tracking import tracked_run

    tags = {
        "stage": stage,
        "mlflow.source.name": f"python -m pipeline.stages.{stage}",
        "mlflow.source.type": "LOCAL",
    }

    def tracked(cfg: DictConfig) -> Any:
        out = Path(cfg.out_dir)
        upstream = upstream_inputs(cfg)
        with (
            staging(out, {key: path for key, _, path in upstream}) as tmp,
            tracked_run(cfg.tracking, cfg, tags=tags, run_name=run_name(cfg, stage)) as tracker,
        ):
            tracker.tag_upstream(upstream)
            agent = OmegaConf.select(cfg, "agent.name")  # stages of one agent
            plugin = None if agent is None else registry.get(str(agent))
            if plugin is not None:
                tracker.preload(plugin.model_modules)
            result = run(writing_to(cfg, tmp))
            swap_in(tmp, out, {"stage": stage})
            remove_checkpoint(out)
            log.info("%s: %s complete", stage, out)
            final = tracker.log_outputs(out, metrics_file)
            line = headline(stage, final)
            if line:
                tracker.describe(line)
            if plugin is not None:
                plugin.log_model(tracker, out)
        return result

    return tracked
