# The study that `dvc repro` runs (dvc.yaml reads this file as its `vars`; the transfer and
# report stages read it through Hydra as `study.*`). Change it here, or for one run with
#   dvc exp run -S conf/study.yaml:experiment=smoke
name: urf-study          # the MLflow experiment of the study's runs
seeds: [0, 1, 2]         # training seeds: every seed runs train -> extract -> retrain -> verify
# Hypothesis 2 units: each seed's pi_M' is judged against the noise floor, pi_M of another
# seed used inside the skill (here the next one): one entry per seed of `seeds`
units: [{seed: 0, floor: 1}, {seed: 1, floor: 2}, {seed: 2, floor: 0}]
seed: 0                  # the seed of the tables and figures (H1, transfer, Fig. 2 and 3)
experiment: full         # conf/experiment/<name>.yaml on top of every stage's config (smoke: tiny)
arenas: [obstacles, wall_hole, corridor]
agents: [qlearning, dqn]      # train + transfer + report
skill_agents: [qlearning, dqn]   # extract, retrain, verify (Hypothesis 2)
skills: [near_obstacle]
