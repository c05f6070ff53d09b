# @package _global_
# The full budget of the DVC study (conf/study.yaml): the embedded defaults of conf/, as
# they are; only the runs are filed under the study's MLflow experiment.
tracking:
  experiment: urf-study
