"""``python -m pipeline.factors``: Hypothesis 2 factor by factor (:mod:`.cli`)."""

from pipeline.factors.cli import main

main()
