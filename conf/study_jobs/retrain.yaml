# @package hydra.sweeper
# dvc.yaml's retrain stage of one arena, agent and skill: every seed of conf/study.yaml and
# both exit rules, one job each (with hydra/launcher=ray, as Ray tasks on both cores).
params:
  seed: ${urf.study:seeds}
  rule: paper,exit_value
