# One candidate environment of the optimal-environment search (docs/environments.md):
# a layout of a family, the agent trained in it at a fixed budget, the objective = the
# suite score of the trained policy.
#   python -m pipeline.stages.design family=obstacles suite=heldout layout.count=9
#   python -m pipeline.stages.design -m family=obstacles suite=heldout     # the search
defaults:
  - design_schema            # pipeline/runtime/schema.py: types and keys
  - family: obstacles        # conf/arena_family/<family>.yaml: sets family and layout (its defaults)
  - suite: heldout           # conf/suite/<suite>.yaml: where the trained policy is judged
  - agent: qlearning         # agent=dqn by option; agent.total_steps is the budget
  - robot: default
  - rf: universal
  - parallel: single
  - tracking: local
  - override hydra/sweeper: design     # conf/hydra/sweeper/design.yaml: Optuna TPE
  - override hydra/launcher: ray       # each trial a Ray task (a cluster: +hydra.launcher.ray.init.address=...)
  - _self_

# layout: {count: 7, ...}    # from family=: the family's parameters (layout.count=9)
layout_seed: 0               # the generator's seed (which lattice sites, the jitter)
copies: 64                   # arena copies the agent trains in
seed: 0                      # training seed
resume: false
out_dir: ${urf.out_dir:design/${family}-${suite.name}-${agent.name}-seed${seed}}
arena_dir: null              # where the report writes designed-<suite>.yaml (null: the sweep directory);
                             # python -m pipeline.design.family promote FILE copies it into conf/arena/
compare: [obstacles, wall_hole, corridor]   # conf/arena files the report trains and scores beside it

eval:                        # the in-arena evaluation of train (conf/config.yaml)
  episodes: 200
  seed: 12345
  trajectories: 20

hydra:
  callbacks:
    design_report:           # after a search: the best layout, history, importance, table
      _target_: pipeline.design.report.DesignReport
  run:
    dir: ${urf.staging:${out_dir}}
  sweep:
    dir: multirun/design-${family}-${suite.name}-${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
