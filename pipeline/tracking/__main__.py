"""``python -m pipeline.tracking``: the tracker process (:mod:`pipeline.tracking.tracker`)."""

from pipeline.tracking.tracker import main

main()
