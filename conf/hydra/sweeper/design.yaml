# The optimal-environment search (python -m pipeline.stages.design -m, docs/environments.md):
# Optuna's TPE over the family's parameters, maximising the design job's suite score.
# The search space is the family's params block itself (pipeline.design.search.suggest_layout),
# so it follows conf/arena_family/<family>.yaml; a parameter given on the command line
# (layout.count=5) is held fixed.
defaults:
  - optuna
  - _self_

sampler:
  _target_: optuna.samplers.TPESampler
  seed: 0                     # the search's own seed: the same trials every time
  n_startup_trials: 10        # random trials before TPE models the objective
direction: maximize
n_trials: 30
n_jobs: 2                     # trials launched at a time (Ray tasks with hydra/launcher=ray)
max_failure_rate: 1.0         # an unsolvable layout is a FAIL trial, not the end of the search
study_name: design-${family}-${suite.name}
storage:                      # the study, readable after the sweep (pipeline.design.search.load_study)
  _target_: pipeline.design.search.optuna_storage
  url: sqlite:///${hydra.sweep.dir}/optuna.db
custom_search_space: pipeline.design.search.suggest_layout
