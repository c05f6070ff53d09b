"""Benchmarks: ``python -m pipeline.bench sim``."""
