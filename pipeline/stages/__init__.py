"""Hydra entry points, one per pipeline stage (``python -m pipeline.stages.<name>``)."""

import logging
import sys
from collections.abc import Callable
from typing import TypeVar

from omegaconf import DictConfig

T = TypeVar("T")
log = logging.getLogger(__name__)


def run_or_exit(run: Callable[[DictConfig], T], cfg: DictConfig) -> T:
    """Run a stage; a bad input (``ValueError``/``FileNotFoundError``) ends it with one line.

    The message is logged and printed as ``error: ...`` and the process exits with status 1.
    """
    try:
        return run(cfg)
    except (ValueError, FileNotFoundError) as e:
        log.error("%s", e)
        sys.exit(f"error: {e}")
