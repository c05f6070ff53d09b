"""Skills as options: a high level reusing the study's skills (``python -m pipeline.hierarchy``)."""
