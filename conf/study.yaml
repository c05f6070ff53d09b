# The study that `dvc repro` runs (dvc.yaml reads this file as its `vars`; the transfer and
# report stages read it through Hydra as `study.*`). Change it here, or for one run with
#   dvc exp run -S conf/study.yaml:experiment=smoke
name: urf-study          # the MLflow experiment of the study's runs
seed: 0                  # one training seed per arena x agent
experiment: full         # conf/experiment/<name>.yaml on top of every stage's config (smoke: tiny)
arenas: [obstacles, wall_hole, corridor]
agents: [qlearning, dqn]      # train + transfer + report
skill_agents: [qlearning, dqn]   # extract, retrain, verify (Hypothesis 2)
skills: [near_obstacle]
