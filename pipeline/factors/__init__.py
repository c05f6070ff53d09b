"""Hypothesis 2 factor by factor, on top of the study: ``python -m pipeline.factors``.

* :mod:`.settings`: ``conf/factors.yaml``, checked;
* :mod:`.jobs`: the stage runs each factor needs (pure plans) and their runner;
* :mod:`.measure`: what is measured in this process (the calibration floor, the committed
  handover, the reward distance);
* :mod:`.judge`: verdicts under the calibrated margins, ``summary.json`` keys, the table;
* :mod:`.cli`: the command.
"""
