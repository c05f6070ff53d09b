"""The Gymnasium id of the arena families, registered lazily on ``import pipeline``."""

from pipeline.arena.registration import register_env

#: The id of every family (:mod:`pipeline.design.family_env`); ``family=`` picks one.
FAMILY_ID = "urf/Family-v0"


def register_family_env() -> None:
    """Register :data:`FAMILY_ID` with Gymnasium (idempotent)."""
    register_env(
        FAMILY_ID,
        "pipeline.design.family_env:family_env",
        "pipeline.design.family_env:family_vector_env",
        {},
    )
