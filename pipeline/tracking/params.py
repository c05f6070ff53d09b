"""A job's config as MLflow params: flattened to dotted keys, within MLflow's limits."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any

#: MLflow's own limits (``mlflow.utils.validation``; copied: importing it imports MLflow).
MAX_PARAM_VAL_LENGTH = 6000
MAX_TAG_VAL_LENGTH = 8000
#: Top-level config keys that are not logged as params (where to log is not a parameter).
EXCLUDED_PARAMS = ("tracking", "hydra")
#: The end of a value cut to MLflow's limit.
TRUNCATED = "...[truncated]"


def flatten_config(
    config: Mapping[str, Any], exclude: Iterable[str] = EXCLUDED_PARAMS
) -> dict[str, str]:
    """MLflow params from a nested config: dotted keys, string values.

    Lists become JSON (``arena.cylinders`` -> ``[{"centre": [0.9, 1.5], ...}]``), an empty
    mapping ``{}``, other values ``str()``. Values longer than MLflow's 6000-character limit
    are cut and end in :data:`TRUNCATED`. Top-level keys in ``exclude`` are skipped.
    """
    out: dict[str, str] = {}

    def walk(node: Mapping[str, Any], prefix: str) -> None:
        for key, value in node.items():
            name = f"{prefix}{key}"
            if isinstance(value, Mapping) and value:
                walk(value, f"{name}.")
            elif isinstance(value, (list, tuple, Mapping)):
                out[name] = json.dumps(value, default=str)
            else:
                out[name] = str(value)

    skip = set(exclude)
    walk({k: v for k, v in _plain(config).items() if k not in skip}, "")
    return {k: _cut(v, MAX_PARAM_VAL_LENGTH) for k, v in out.items()}


def _cut(value: str, limit: int) -> str:
    return value if len(value) <= limit else value[: limit - len(TRUNCATED)] + TRUNCATED


def _plain(config: Mapping[str, Any]) -> dict[str, Any]:
    """A resolved plain-dict copy of a config (an OmegaConf node or a mapping)."""
    if type(config).__module__.startswith("omegaconf"):
        from omegaconf import OmegaConf

        return OmegaConf.to_container(config, resolve=True)  # type: ignore[return-value]
    return dict(config)
