# @package hydra.sweeper
# dvc.yaml's extract stage of one arena, agent and skill: every seed of conf/study.yaml.
params:
  seed: ${urf.study:seeds}
