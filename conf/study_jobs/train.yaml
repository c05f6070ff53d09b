# @package hydra.sweeper
# dvc.yaml's train stage of one arena: every agent and seed of conf/study.yaml, one job each
# (with hydra/launcher=ray, as Ray tasks on both cores).
params:
  agent: ${urf.study:agents}
  seed: ${urf.study:seeds}
