# Learn pi_M' from scratch on the skill MDP M' (SkillEnv), one exit rule per run:
#   python -m pipeline.stages.retrain arena=obstacles skill=near_obstacle rule=exit_value seed=0
# Same algorithm and settings as train (conf/agent), except policy selection: M' has no
# success criterion, so the final Q-table or network is kept (agent.select_episodes: 0),
# and for agents with a conf/retrain_agent/<agent>.yaml (dqn) the budget on M'.
defaults:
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
rule: exit_value             # exit reward: paper (eq. 3, Q_M(s, a)) or exit_value (r + gamma V_M(s'))
extract_dir: artifacts/extract/${arena.name}-${agent.name}-${skill.name}-seed${seed}   # holds skill_rf.npz
out_dir: artifacts/retrain/${arena.name}-${agent.name}-${skill.name}-${rule}-seed${seed}

agent:
  select_episodes: 0

eval:
  episodes: 200              # greedy episodes of M' from skill starts (mean return of pi_M', pi_M)
  seed: 12345

hydra:
  run:
    dir: ${out_dir}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
