# Tabular Q-learning (the paper's algorithm), the same settings in every arena.
defaults:
  - /agent_qlearning_schema@_here_       # pipeline/runtime/schema.py
  - _self_

name: qlearning
total_steps: 1000000     # robot-steps over all K copies
gamma: 0.98
alpha_start: 0.2         # learning rate, linear schedule over the run
alpha_end: 0.02
epsilon_start: 0.1       # exploration, linear schedule over the run
epsilon_end: 0.02
q_init: 20.0           # optimistic: drives exploration out of greedy loops (wall_hole needs it)
# Discretisation (see pipeline/arena/discretise.py): 5 x 8 x 2^9 = 20,480 states
dist_edges: [0.5, 1.0, 2.0, 3.0]   # light-distance bin edges (m)
angle_bins: 8                      # light-bearing sectors
near: 0.3                          # a proximity ray reading below this (m) is "near"
log_every_steps: 20000   # one learning-curve point per this many steps
progress_every_s: 15     # progress line on the console at most this often
# Policy selection: every select_every_steps the greedy policy runs from select_episodes
# fixed validation starts (drawn from the training seed); the best-scoring Q is kept.
# select_episodes: 0 keeps the final Q.
select_every_steps: 100000
select_episodes: 100
