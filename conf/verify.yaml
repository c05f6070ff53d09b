# Compare pi_M' with pi_M on the skill, for every rule in retrain_dirs:
#   python -m pipeline.stages.verify arena=obstacles skill=near_obstacle seed=0
#   python -m pipeline.stages.verify arena=wall_hole agent=dqn seed=1 reference_train_dir=PATH reference_seed=2
# Writes verify.json (the metrics) and verify.md (a table).
defaults:
  - verify_schema             # pipeline/runtime/schema.py: types and keys
  - arena: obstacles
  - agent: qlearning
  - robot: default
  - rf: universal
  - skill: near_obstacle
  - tracking: local         # MLflow: one run per stage job (tracking=off: none)
  - _self_
  - experiment: null       # conf/experiment/: changes on top of all of the above

seed: 0
train_dir: artifacts/train/${arena.name}/${agent.name}-seed${seed}       # q_table.npz (pi_M)
extract_dir: artifacts/extract/${arena.name}-${agent.name}-${skill.name}/seed${seed}   # skill_rf.npz, experience.npz
retrain_dirs:                                                            # q_skill.npz per rule (pi_M')
  paper: artifacts/retrain/${arena.name}-${agent.name}-${skill.name}/paper-seed${seed}
  exit_value: artifacts/retrain/${arena.name}-${agent.name}-${skill.name}/exit_value-seed${seed}
# optional: q_table.npz of pi_M from another training seed -> skill/baseline/agreement_*, how
# far two runs of the same learner on M itself agree on the skill (the ceiling of learning)
reference_train_dir: null
reference_seed: null           # its training seed (must differ from seed)
out_dir: ${urf.out_dir:verify/${arena.name}-${agent.name}-${skill.name}/seed${seed}}

eval:                        # the same starts as train's evaluation (conf/config.yaml)
  episodes: 200
  seed: 12345
  paired: 1000               # h2.starts and h2.visits (one key, so experiments shrink both)

# Hypothesis 2 against the simulator (pipeline/skills/h2/measures.py), written to h2.npz and as
# skill/<policy>/{a1,t5,mean_loss,paired_*,d_*,mcnemar_*} (policy: each rule, and floor =
# pi_M of reference_train_dir used inside the skill)
h2:
  starts: ${eval.paired}     # paired evaluation starts (after eval's, from eval.seed)
  visits: ${eval.paired}     # greedy skill visits of pi_M whose Q^{pi_M}(pose, a) is rolled out
  loss_small: 1.0            # a1: share of visits where the policy's action costs pi_M <= this
  loss_large: 5.0            # t5: share where it costs more than this

# The verdict over the study's seeds (the report stage; pipeline/skills/h2/verdict.py)
verdict:
  exact_agreement: 1.0       # (a) tabular: exact-model exit_value agreement on every unit
  a1_margin: -0.03           # (b) IQM of a1 - a1(floor): 95 % lower bound >= this
  a1_min: 0.90               # (b) and a1 >= this in every arena
  t5_margin: 0.01            # (c) t5 <= t5(floor) + this in every arena
  # (d) per agent, calibrated on the floor of the calibration seeds below (docs/skills.md,
  # "Calibrated margins"): the 95 % quantile over 200 resampled 3-seed studies of the floor's
  # largest |90 % CI end| (success, return) and of its worst unit's loss. Derived 2026-12-21
  # by python -m pipeline.factors factors=[calibrate] from 60 floor units per agent (seeds
  # 5-9; tabular: 0.072, 1.29, 0.275; DQN: 0.036, 0.88, 0.016), rounded up
  margins:
    qlearning:
      success_margin: 0.072  # 90 % CI of the pooled paired success difference within +-this
      return_margin: 1.29    # ... and of the discounted return within +-this
      unit_loss: 0.275       # no unit loses more success than this
    dqn:
      success_margin: 0.036
      return_margin: 0.88
      unit_loss: 0.016
  replicates: 2000           # bootstrap replicates
  seed: 0                    # bootstrap RNG

# How verdict.margins are derived (pipeline/skills/h2/calibration.py; run by
# python -m pipeline.factors factors=[calibrate]): the floor's units on these training
# seeds (every ordered pair), studies of the study's size resampled from them. Three seeds
# (5-7: 18 floor units per agent) gave margins that the study's own tabular floor failed
# (return CI [-1.02, 0.56] against +-0.82): resampling 3-seed studies from 3 seeds cannot
# show more spread than those 3 seeds have. Five seeds (60 units per agent) replace them.
calibration:
  seeds: [5, 6, 7, 8, 9]     # not the study's seeds, nor the factors' extra ones (3, 4)
  studies: 200               # simulated studies of the test's size
  quantile: 0.95             # the floor passes (d) in this share of them
  replicates: 500            # bootstrap replicates per simulated study
  seed: 0

hydra:
  run:
    dir: ${urf.staging:${out_dir}}   # out_dir is staged beside it (pipeline.core.staging.staging)
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
