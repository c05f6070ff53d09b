# Hypothesis 2 factor by factor, on top of the study's artefacts: python -m pipeline.factors
# (docs/results.md, "Why pi_M' loses, factor by factor"). Every factor keeps pi_M (the study's
# train artefacts and seeds) and the verdict's criteria, and changes one thing; each job is a
# stage run (python -m pipeline.stages.<stage>) into out_dir; the verdicts go to report_dir.
study_dir: artifacts          # the study's artefacts (dvc repro): train, extract, retrain, verify
out_dir: artifacts/factors    # <out_dir>/<factor>/<stage>/...: the same layout as the study's
report_dir: artifacts/factors/report   # summary.json, factors.md, factors.png (reports/ is the report stage's DVC out)
factors: [calibrate, commit, oracle_rf, budget4, resolution, return_to_go, distance]
arenas: [obstacles, wall_hole, corridor]
agents: [qlearning, dqn]
seeds: [0, 1, 2]              # the study's training seeds: the units every factor judges
rules: [paper, exit_value]    # the study's exit rules
skill: near_obstacle
experiment: full              # conf/experiment/<name>.yaml of every job (smoke: tiny)
jobs: 2                       # stage processes at a time
stage_args: [tracking=off]    # given to every stage job
# calibrate: the floor (pi_M of another seed inside the skill) on verify.yaml's calibration
# seeds; the margins it derives are written into conf/verify.yaml (verdict.margins) by hand,
# before any factor is judged
# commit: after pi_M' leaves the skill, pi_M keeps control for `hold` ticks even inside it;
# every failed episode gets its kind from the last `window` ticks (pipeline/skills/h2/handover.py)
commit:
  hold: 20
  window: 100
# budget4: pi_M' retrained with four times the budget on M' (the schedules scale with it), for
# the rule that fails most (exit_value), for the agents listed here: the tabular agent (27
# core-minutes). The DQN's, 4x its 100,000 steps on M' (~30 core-minutes more):
#   budget4.overrides.dqn=[agent.total_steps=400000,agent.select_every_steps=40000,agent.collector.epsilon_frames=200000]
budget4:
  rules: [exit_value]
  overrides:
    qlearning: [agent.total_steps=4000000, agent.select_every_steps=400000]
# resolution: the tabular agent on a finer sensor discretisation (4x the states: 10 light
# distances x 16 bearings x 2^9 ray patterns), the whole chain retrained: train, extract,
# retrain, verify (its floor: the finer pi_M of the next seed)
resolution:
  qlearning: ['agent.dist_edges=[0.25,0.5,0.75,1.0,1.5,2.0,2.5,3.0,4.0]', agent.angle_bins=16]
# return_to_go: the exit reward of pipeline/skills/tables.py, judged on these seeds (the
# study's and two more, trained into <out_dir>/seeds); floors: the next seed of the list
return_to_go:
  seeds: [0, 1, 2, 3, 4]
# distance: per unit and rule, the RMSE of R' paid - Q^{pi_M}(exit pose, exit action) over
# the exits pi_M' takes from pi_M's skill visits; its Spearman with the unit's success loss
# (oracle and return_to_go: their factors' pi_M', so run those factors first)
distance:
  rules: [paper, exit_value, oracle, return_to_go]
  replicates: 2000
  seed: 0
