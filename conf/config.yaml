# urf-pipeline: one universal RF, one learner, many arenas.
#   python -m pipeline.stages.train arena=corridor agent=qlearning seed=0 out_dir=PATH
#   python -m pipeline.stages.train -m agent=qlearning,dqn seed=0,1,2 hydra/launcher=ray
defaults:
  - config_schema          # pipeline/runtime/schema.py: types and keys of every group
  - arena: obstacles
  - agent: qlearning
  - robot: default
  - rf: universal
  - parallel: single
  - tracking: local
  - _self_
  - experiment: null       # conf/experiment/: changes on top of all of the above

seed: 0                      # drives training starts, exploration and Ray workers
resume: false                # agent=dqn: continue from <out_dir>.checkpoint/checkpoint.pt
out_dir: ${urf.out_dir:train/${arena.name}/${agent.name}-seed${seed}}   # docs/running.md: where outputs go

eval:
  episodes: 200              # greedy evaluation from this many random starts
  seed: 12345                # fixed: every run is judged on the same starts
  trajectories: 20           # how many of them trajectories.png draws

hydra:
  callbacks:
    sweep_summary:                # prints and saves summary.md/.csv of a multirun
      _target_: pipeline.runtime.sweep.SweepSummary
  run:
    dir: ${urf.staging:${out_dir}}   # out_dir is staged beside it (pipeline.core.staging.staging)
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
