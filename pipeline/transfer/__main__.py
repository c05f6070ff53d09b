"""``python -m pipeline.transfer``: the partial order over any arenas (:mod:`.cli`)."""

from pipeline.transfer.cli import main

main()
