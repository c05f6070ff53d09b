"""The universal reinforcement function (eq. 1 of the paper): :mod:`pipeline.rewards.universal`."""
