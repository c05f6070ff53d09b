# Compare pi_M' with pi_M on the skill, for every rule in retrain_dirs:
#   python -m pipeline.stages.verify arena=obstacles skill=near_obstacle seed=0
# Writes verify.json (the metrics) and verify.md (a table).
defaults:
  - arena: obstacles
  - agent: qlearning
  - robot: default
  - rf: universal
  - skill: near_obstacle
  - tracking: local         # MLflow: one run per stage job (tracking=off: none)
  - _self_
  - experiment: null       # conf/experiment/: changes on top of all of the above

seed: 0
train_dir: artifacts/train/${arena.name}-${agent.name}-seed${seed}       # q_table.npz (pi_M)
extract_dir: artifacts/extract/${arena.name}-${agent.name}-${skill.name}-seed${seed}   # skill_rf.npz, experience.npz
retrain_dirs:                                                            # q_skill.npz per rule (pi_M')
  paper: artifacts/retrain/${arena.name}-${agent.name}-${skill.name}-paper-seed${seed}
  exit_value: artifacts/retrain/${arena.name}-${agent.name}-${skill.name}-exit_value-seed${seed}
# optional: q_table.npz of pi_M from another training seed -> skill/baseline/agreement_*, how
# far two runs of the same learner on M itself agree on the skill (the ceiling of learning)
reference_train_dir: null
out_dir: artifacts/verify/${arena.name}-${agent.name}-${skill.name}-seed${seed}

eval:                        # the same starts as train's evaluation (conf/config.yaml)
  episodes: 200
  seed: 12345

hydra:
  run:
    dir: ${out_dir}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
