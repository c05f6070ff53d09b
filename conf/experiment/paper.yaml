# @package _global_
# The paper's study (Hypothesis 1): the same tabular Q-learning and universal RF in the
# three arenas, several seeds. Run it as a sweep:
#   python -m pipeline.stages.train --multirun experiment=paper
# (add hydra/launcher=ray to run the jobs as Ray tasks).
defaults:
  - override /agent: qlearning

tracking:
  experiment: urf-paper

hydra:
  sweeper:
    params:
      arena: obstacles,wall_hole,corridor
      seed: 0,1,2
