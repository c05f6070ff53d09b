# Skills as options: python -m pipeline.hierarchy (docs/hierarchy.md). A high level learns,
# under the universal RF, when to take a primitive action and when to hand over to an
# option: one skill learned in one arena of the study, its initiation set S_skill, its
# policy pi_M' (or pi_M), stopping when S_skill ends or after `cap` ticks. Baselines: flat
# tabular Q-learning and the DQN from scratch (the train stage), at the same environment
# steps (every tick an option takes counts), and every pi_M zero-shot.
study_dir: artifacts          # the study's train and retrain artefacts (read only)
out_dir: artifacts/hierarchy  # <out_dir>/<learner>/seed<s>/: one run per learner and seed
report_dir: artifacts/hierarchy/report   # summary.json, hierarchy.md, curves.png, choices.png
logs: runs/hierarchy/logs     # one log per job (outside the runs' directories)
arena: gauntlet               # conf/arena: where every learner is trained and judged
suite: gauntlet               # conf/suite: the held-out layouts (final success)
skill: near_obstacle          # every option's S_skill
skill_arenas: [obstacles, wall_hole, corridor]   # one option per arena, in this order
rule: paper                   # pi_M' of this exit rule (the study retrains paper and exit_value)
cap: 100                      # ticks an option runs at most before the high level chooses again
study_seeds: [0, 1, 2]        # learner seed s takes its options from study seed study_seeds[s mod 3]
seeds: [0, 1, 2, 3, 4]        # the learners' seeds; every measure is paired by seed
# options: pi_M' options, SMDP Q-learning; options_pi_m: pi_M as the options' policies;
# flat_*: the train stage from scratch; options_intra (not run by default): intra-option
# updates (docs/hierarchy.md: they do worse). hierarchy/dvc.yaml runs these four.
learners: [options, options_pi_m, flat_qlearning, flat_dqn]
budget: 500000                # environment steps per run (robot-steps over all K copies)
eval_every: 50000             # a learning-curve point: greedy success on the seed's validation starts ...
validation: 40                # ... this many, the first draw of the seed (every learner selects on them)
threshold: 0.9                # steps to this greedy success (a run that never gets there: budget)
eval: {seed: 12345, episodes: 100}   # the default layout's final evaluation starts (the train stage's seed)
jobs: 2                       # runs at a time
stage_args: []                # more overrides for every flat (train-stage) run
tracking: local               # conf/tracking: every run is an MLflow run (off: none) ...
experiment: urf-hierarchy     # ... in this experiment, under the sweep hierarchy-<arena>
bootstrap: {replicates: 4000, level: 0.9, seed: 0}
# A size: values on top of the keys above (a KEY=VALUE override wins over them), chosen by
# `size` (or size=NAME): full is the measurement of docs/hierarchy.md, smoke a quick look
# that runs every stage and learns nothing (tests/test_dvc_study.py runs it).
size: full
sizes:
  full: {}
  smoke: {budget: 6400, eval_every: 3200, validation: 4, seeds: [0, 1], study_seeds: [0, 1],
          eval: {seed: 12345, episodes: 8}, suite: gauntlet-smoke}
