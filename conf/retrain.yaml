# Learn pi_M' from scratch on the skill MDP M' (SkillEnv), one exit rule per run:
#   python -m pipeline.stages.retrain arena=obstacles skill=near_obstacle rule=exit_value seed=0
#   python -m pipeline.stages.retrain arena=corridor agent=dqn rule=paper extract_dir=PATH out_dir=PATH
# Same algorithm and settings as train (conf/agent), and the same policy-selection rule:
# the best greedy snapshot on fixed validation starts (from the training seed), scored by
# its own MDP's objective. M' has no success criterion, so there the score is the mean
# discounted return in M' (agent.select_by: return); pi_M is scored by its success in M.
# Agents with a conf/retrain_agent/<agent>.yaml (dqn) get their budget on M' there.
defaults:
  - retrain_schema            # pipeline/runtime/schema.py: types and keys
  - arena: obstacles
  - agent: qlearning
  - robot: default
  - rf: universal
  - skill: near_obstacle
  - tracking: local         # MLflow: one run per stage job (tracking=off: none)
  - optional retrain_agent@agent: ${agent}   # conf/retrain_agent/<agent>.yaml: the budget on M'
  - _self_
  - experiment: null       # conf/experiment/: changes on top of all of the above

seed: 0                      # drives starts and exploration of the Q-learner on M'
rule: exit_value             # exit reward: paper (eq. 3, Q_M(s, a)) or exit_value (r + gamma V_M(s'));
                             # or measured by rollout (pipeline/skills/tables.py): oracle, return_to_go
extract_dir: artifacts/extract/${arena.name}-${agent.name}-${skill.name}/seed${seed}   # holds skill_rf.npz
out_dir: ${urf.out_dir:retrain/${arena.name}-${agent.name}-${skill.name}/${rule}-seed${seed}}

agent:
  select_by: return          # policy selection on M': mean discounted return in M'

# The exit rewards measured in the simulator (rule=oracle or return_to_go), written to
# out_dir/exit_table.npz: tables per (cell, action) of Q^{pi_M}(pose, a) by rollout
tables:
  cells: qlearning           # the agent whose discretisation indexes the tables (every agent's)
  episodes: 2000             # return_to_go: greedy episodes of pi_M from starts of M ...
  seed: 777                  # ... drawn with this seed (not eval.seed: not the verify starts)
  cap: 8                     # oracle: rolled-out exits of pi_M's experience per (cell, action)

eval:
  episodes: 200              # greedy episodes of M' from skill starts (mean return of pi_M', pi_M)
  seed: 12345

hydra:
  run:
    dir: ${urf.staging:${out_dir}}   # out_dir is staged beside it (pipeline.core.staging.staging)
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
