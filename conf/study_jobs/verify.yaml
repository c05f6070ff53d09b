# @package _global_
# dvc.yaml's verify stage of one arena, agent and skill: every Hypothesis 2 unit of
# conf/study.yaml, one job each; a unit's noise floor is pi_M of its `floor` seed.
hydra:
  sweeper:
    params:
      seed: ${urf.study:units.seed}
reference_seed: ${urf.floor:${seed}}
