"""Hydra entry points, one per pipeline stage (``python -m pipeline.stages.<name>``).

Each is a thin main: it composes its config and calls the stage lifecycle of
:mod:`pipeline.runtime.lifecycle` with the feature code that does the work.
"""
