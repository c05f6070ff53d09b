# @package _global_
# The DQN study: the same neural Q-learner (conf/agent/dqn.yaml) and universal RF in the
# three paper arenas, two seeds. Run it as a sweep:
#   python -m pipeline.stages.train --multirun experiment=dqn
# Each job writes multirun/<date>/<job>/train/<arena>/dqn-seed<seed>/ (q_net.pt, metrics.json, ...).
defaults:
  - override /agent: dqn

tracking:
  experiment: urf-dqn

hydra:
  sweeper:
    params:
      arena: obstacles,wall_hole,corridor
      seed: 0,1
