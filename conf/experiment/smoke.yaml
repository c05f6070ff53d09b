# @package _global_
# A tiny budget for tests and a quick look: every stage runs, nothing is learned well.
#   dvc exp run -S conf/study.yaml:experiment=smoke   (or: python -m pipeline.stages.train experiment=smoke)
agent:
  total_steps: 6400
eval:
  episodes: 20
  trajectories: 4
  paired: 40
tracking:
  experiment: urf-smoke
