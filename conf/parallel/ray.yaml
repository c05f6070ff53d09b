# W Ray arena workers per job, each with its own PyBullet client of K copies; the job's
# learner merges their transitions into one Q-table (see pipeline/core/parallel.py).
defaults:
  - single
  - _self_
workers: 2
ray_threads: 1         # one core per worker
