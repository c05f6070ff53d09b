# Extract the skill RF (eq. 3 and exit_value) from a trained Q-table:
#   python -m pipeline.stages.extract arena=obstacles skill=near_obstacle seed=0
#   python -m pipeline.stages.extract arena=corridor agent=dqn train_dir=PATH out_dir=PATH
# The arena, robot, rf and agent groups say what the Q-table in train_dir must have been
# trained with; a Q-table of another arena or discretisation is refused.
defaults:
  - extract_schema            # pipeline/runtime/schema.py: types and keys
  - arena: obstacles
  - agent: qlearning
  - robot: default
  - rf: universal
  - skill: near_obstacle
  - tracking: local         # MLflow: one run per stage job (tracking=off: none)
  - _self_
  - experiment: null       # conf/experiment/: changes on top of all of the above

seed: 0                      # drives the rollout starts and their exploration
train_dir: artifacts/train/${arena.name}/${agent.name}-seed${seed}   # holds q_table.npz
out_dir: ${urf.out_dir:extract/${arena.name}-${agent.name}-${skill.name}/seed${seed}}

rollout:                     # the experience of pi_M the exits are observed in
  episodes: 1000             # episodes from the start region (~130 steps each)
  epsilon: 0.1               # epsilon-greedy on Q_M, so every action is seen near the policy

figure:
  max_dots: 3000             # skill_rf.png draws at most this many exits

hydra:
  run:
    dir: ${urf.staging:${out_dir}}   # out_dir is staged beside it (pipeline.core.staging.staging)
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
