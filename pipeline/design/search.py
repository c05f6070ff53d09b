"""The optimal-environment search's Optuna side: the search space and the study's storage.

The search space is generated from the family's ``params`` (``conf/arena_family``): the
Optuna sweeper calls :func:`suggest_layout` for every trial (``custom_search_space`` of
``conf/hydra/sweeper/design.yaml``), which suggests each parameter within its range
(an integer one as an integer) under the key ``layout.<name>``, the override the trial's
job gets. :func:`optuna_storage` gives the study's SQLite storage; :func:`load_study`
reads a finished study back.
"""

from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from pipeline.design.family import load_family, param_space


def suggest_layout(config: DictConfig, trial: Any) -> None:
    """Suggest every parameter of ``config.family`` within its range, as ``layout.<name>``.

    Parameters fixed on the command line (``layout.count=5`` beside ``-m``) are not
    searched: the sweeper has already recorded them as the trial's fixed values.
    """
    fixed = set(trial.user_attrs)
    for p in param_space(load_family(str(config.family))).values():
        key = f"layout.{p.name}"
        if key in fixed:
            continue
        if p.integer:
            trial.suggest_int(key, int(p.low), int(p.high))
        else:
            trial.suggest_float(key, p.low, p.high)


def optuna_storage(url: str) -> Any:
    """Optuna's RDB storage at ``url`` (``sqlite:///path``), created if absent.

    Optuna 2.10 (which the Hydra sweeper pins) stamps a new database's schema version on
    a connection it never commits, which SQLAlchemy 2 rolls back ("assert version is not
    None" on opening). The stamp is made here, committed, before Optuna opens it.
    """
    import sqlalchemy
    from alembic.migration import MigrationContext
    from optuna.storages import RDBStorage
    from optuna.storages._rdb import models
    from optuna.storages._rdb.storage import _VersionManager

    if url.startswith("sqlite:///"):
        Path(url.removeprefix("sqlite:///")).parent.mkdir(parents=True, exist_ok=True)
    engine = sqlalchemy.create_engine(url)
    try:
        models.BaseModel.metadata.create_all(engine)
        versions = object.__new__(_VersionManager)  # its __init__ would stamp, uncommitted
        versions.url = url
        with engine.begin() as connection:
            context = MigrationContext.configure(connection)
            if context.get_current_revision() is None:
                context.stamp(versions._create_alembic_script(), versions.get_head_version())
    finally:
        engine.dispose()
    return RDBStorage(url)


def load_study(url: str, name: str) -> Any:
    """The Optuna study ``name`` stored at ``url``."""
    import optuna

    return optuna.load_study(study_name=name, storage=optuna_storage(url))
