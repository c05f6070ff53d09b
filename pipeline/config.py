"""Where the Hydra config tree lives, and loading one group file outside Hydra."""

from pathlib import Path
from typing import Any

import yaml
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

#: The project's Hydra config tree (``conf/`` at the repository root).
CONF_DIR = Path(__file__).resolve().parents[1] / "conf"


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
