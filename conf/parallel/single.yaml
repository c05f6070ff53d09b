# One process, no Ray: the learner steps its own K arena copies (online Q-learning).
workers: 0             # W Ray arena workers per training job (0: in-process)
address: null          # Ray cluster: null = start a local Ray; "auto", "host:port", "ray://..."
num_cpus: null         # CPUs of a local Ray (null: all of this machine)
cpus_per_worker: 1     # Ray CPUs reserved by each arena worker actor
ray_threads: 0         # PyBullet rayTestBatch threads per process (0: all cores, 1: one)
round_ticks: 50        # ticks each worker collects per round (one Q-table broadcast)
max_restarts: 3        # restarts of a dead worker before the job fails
round_timeout_s: 300   # a round that takes longer fails the job (never hang)
