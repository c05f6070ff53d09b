# The transfer matrix: the greedy policy trained in arena i, evaluated in arena j.
#   python -m pipeline.stages.transfer
#   python -m pipeline.stages.transfer artifacts=PATH 'extra_targets=[open,designed-heldout]'
# Sources: the policies of the study (conf/study.yaml: arenas x agents x seeds) under
# artifacts/train. Also writes the partial order over the study's arenas (order.json, order.png).
defaults:
  - transfer_schema        # pipeline/runtime/schema.py: types and keys
  - study@study            # conf/study.yaml: arenas, agents, seed
  - tracking: local
  - _self_
  - experiment: null       # conf/experiment/: changes on top of all of the above

artifacts: artifacts                 # the policies: <artifacts>/train/<arena>/<agent>-seed<seed>/
extra_targets: [open]                # arenas a policy is also evaluated in (not trained in)
out_dir: ${urf.out_dir:transfer}

eval:                        # the same starts as train's evaluation (conf/config.yaml)
  episodes: 200
  seed: 12345

order:                       # A >= B: pi_A in B no worse than pi_B (pipeline/transfer/order.py, docs/order.md)
  margin: 0.05               # a loss of success up to this still counts as "no worse"
  confidence: 0.9            # two-sided bootstrap CI: its lower bound must be >= -margin
  replicates: 2000           # bootstrap replicates (seeds, then starts, resampled)
  seed: 0                    # of the bootstrap

hydra:
  run:
    dir: ${urf.staging:${out_dir}}   # out_dir is staged beside it (pipeline.core.staging.staging)
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
