# The fresh DQN on the skill MDP M' (retrain stage, agent=dqn): the agent's own settings
# (conf/agent/dqn.yaml) with a budget for M', whose episodes end on leaving the skill
# (~15 steps against ~65 in M). The epsilon schedule is shortened in proportion.
# Measured (obstacles, seed 0): see docs/results.md "Hypothesis 2 on the arenas, DQN".
total_steps: 100000
select_every_steps: 10000    # ten policy-selection points, as the tabular agent has on M'
collector:
  epsilon_frames: 50000
