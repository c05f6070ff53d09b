# The study's report (reports/index.md + figures):
#   python -m pipeline.stages.report
#   python -m pipeline.stages.report artifacts=PATH out_dir=PATH tracking=off
# Reads what the other stages wrote for the study (conf/study.yaml) under `artifacts`.
defaults:
  - study_stage_schema        # pipeline/runtime/schema.py: types and keys
  - study@study            # conf/study.yaml: arenas, agents, skills, seed
  - rf: universal          # K_min, drawn as the light's disc in Fig. 1
  - tracking: local        # the report is logged as an MLflow run of its own
  - _self_
  - experiment: null       # conf/experiment/: changes on top of all of the above

artifacts: artifacts       # the stages' outputs: train/, extract/, verify/, transfer/
out_dir: ${urf.out_dir:report}     # dvc.yaml: reports

hydra:
  run:
    dir: ${urf.staging:${out_dir}}   # out_dir is staged beside it (pipeline.core.staging.staging)
  job:
    chdir: false
