# The study end to end: `dvc repro` (what it runs: conf/study.yaml; parameters: conf/).
# Every stage is a `python -m pipeline.stages.<name>` Hydra app; its params are the conf/
# files it composes (DVC only watches them; conf/ stays the one source of truth) and its
# deps the code it runs (generated from the import graph: python -m pipeline.runtime.deps)
# and the artefacts it reads. Paths: pipeline/core/paths.py. The train,
# extract, retrain and verify stages are Hydra multiruns over the units of a group (an arena;
# an arena, agent and skill): conf/study_jobs/<stage>.yaml sweeps the seeds (and agents,
# rules) of conf/study.yaml, and each job writes its unit's own directory inside the stage's
# one DVC out. Every job is given its out_dir: a stage's own default is runs/<stage>/...,
# outside the study's artefacts.
vars:
  - conf/study.yaml          # name, seeds, units, experiment, arenas, agents, skill_agents, skills

stages:
  train:                     # Hypothesis 1: one universal RF, one learner, every arena:
    matrix:                  # a stage per arena; its jobs (every agent x seed, conf/study_jobs/)
      arena: ${arenas}       # run as Ray tasks of one Hydra multirun (both cores)
    cmd: >-
      python -m pipeline.stages.train --multirun hydra/launcher=ray +study_jobs=train
      +hydra.launcher.ray.init.include_dashboard=false
      arena=${item.arena} experiment=${experiment} tracking.sweep_id=study-${name}
      'out_dir=artifacts/train/${item.arena}/\${agent.name}-seed\${seed}'
      hydra.sweep.dir=runs/study/train/${item.arena}
    deps:                    # the code of a stage that runs an agent (pipeline/agents: the plugins)
      - pipeline/__init__.py
      - pipeline/agents
      - pipeline/arena/__init__.py
      - pipeline/arena/core.py
      - pipeline/arena/discretise.py
      - pipeline/arena/episodes.py
      - pipeline/arena/evaluate.py
      - pipeline/arena/figures.py
      - pipeline/arena/gym_env.py
      - pipeline/arena/layout.py
      - pipeline/arena/probe.py
      - pipeline/arena/registration.py
      - pipeline/arena/robot.py
      - pipeline/arena/schema.py
      - pipeline/arena/torchrl_env.py
      - pipeline/arena/vector_env.py
      - pipeline/core
      - pipeline/design/__init__.py
      - pipeline/design/family.py
      - pipeline/design/family_env.py
      - pipeline/design/generators.py
      - pipeline/design/reach.py
      - pipeline/design/registration.py
      - pipeline/mdp/__init__.py
      - pipeline/mdp/_matrix.py
      - pipeline/mdp/estimate.py
      - pipeline/mdp/finite.py
      - pipeline/mdp/rules.py
      - pipeline/mdp/skill.py
      - pipeline/report/__init__.py
      - pipeline/report/headlines.py
      - pipeline/rewards
      - pipeline/runtime/__init__.py
      - pipeline/runtime/lifecycle.py
      - pipeline/runtime/schema.py
      - pipeline/runtime/stage_help.py
      - pipeline/runtime/sweep.py
      - pipeline/skills/__init__.py
      - pipeline/skills/env.py
      - pipeline/skills/exits.py
      - pipeline/skills/experience.py
      - pipeline/skills/h2/__init__.py
      - pipeline/skills/h2/calibration.py
      - pipeline/skills/h2/checks.py
      - pipeline/skills/h2/measures.py
      - pipeline/skills/h2/oracle.py
      - pipeline/skills/h2/verdict.py
      - pipeline/skills/predicate.py
      - pipeline/skills/rf.py
      - pipeline/skills/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/train.py
      - pipeline/tracking
      - pipeline/transfer/__init__.py
      - pipeline/transfer/order.py
      - conf/agent               # every agent of the study (a file per agent)
      - conf/study_jobs/train.yaml
    params:
      - conf/study.yaml:
          - agents
          - seeds
      - conf/config.yaml:
      - conf/arena/${item.arena}.yaml:
      - conf/robot/default.yaml:
      - conf/rf/universal.yaml:
      - conf/experiment/${experiment}.yaml:
    outs:
      - artifacts/train/${item.arena}

  extract:                   # the skill RF of each trained policy (both exit rules), every seed:
    matrix:                  # one Hydra multirun in one process (its jobs take seconds)
      arena: ${arenas}
      agent: ${skill_agents}
      skill: ${skills}
    cmd: >-
      python -m pipeline.stages.extract --multirun +study_jobs=extract
      arena=${item.arena} agent=${item.agent}
      skill=${item.skill} experiment=${experiment} tracking.sweep_id=study-${name}
      'train_dir=artifacts/train/${item.arena}/${item.agent}-seed\${seed}'
      'out_dir=artifacts/extract/${item.arena}-${item.agent}-${item.skill}/seed\${seed}'
      hydra.sweep.dir=runs/study/extract/${item.arena}-${item.agent}-${item.skill}
    deps:
      - pipeline/__init__.py
      - pipeline/agents/__init__.py
      - pipeline/agents/base.py
      - pipeline/agents/dqn
      - pipeline/agents/learner_config.py
      - pipeline/agents/learning.py
      - pipeline/agents/limits.py
      - pipeline/agents/registry.py
      - pipeline/agents/tabular
      - pipeline/arena/__init__.py
      - pipeline/arena/core.py
      - pipeline/arena/discretise.py
      - pipeline/arena/episodes.py
      - pipeline/arena/evaluate.py
      - pipeline/arena/figures.py
      - pipeline/arena/gym_env.py
      - pipeline/arena/layout.py
      - pipeline/arena/probe.py
      - pipeline/arena/registration.py
      - pipeline/arena/robot.py
      - pipeline/arena/schema.py
      - pipeline/arena/torchrl_env.py
      - pipeline/arena/vector_env.py
      - pipeline/core
      - pipeline/design/__init__.py
      - pipeline/design/family.py
      - pipeline/design/family_env.py
      - pipeline/design/generators.py
      - pipeline/design/reach.py
      - pipeline/design/registration.py
      - pipeline/mdp/__init__.py
      - pipeline/mdp/_matrix.py
      - pipeline/mdp/estimate.py
      - pipeline/mdp/finite.py
      - pipeline/mdp/rules.py
      - pipeline/mdp/skill.py
      - pipeline/report/__init__.py
      - pipeline/report/headlines.py
      - pipeline/rewards
      - pipeline/runtime/__init__.py
      - pipeline/runtime/lifecycle.py
      - pipeline/runtime/schema.py
      - pipeline/runtime/skill_inputs.py
      - pipeline/runtime/stage_help.py
      - pipeline/runtime/sweep.py
      - pipeline/skills/__init__.py
      - pipeline/skills/env.py
      - pipeline/skills/exits.py
      - pipeline/skills/experience.py
      - pipeline/skills/figures.py
      - pipeline/skills/h2/__init__.py
      - pipeline/skills/h2/calibration.py
      - pipeline/skills/h2/checks.py
      - pipeline/skills/h2/measures.py
      - pipeline/skills/h2/oracle.py
      - pipeline/skills/h2/unit.py
      - pipeline/skills/h2/verdict.py
      - pipeline/skills/kept.py
      - pipeline/skills/predicate.py
      - pipeline/skills/rf.py
      - pipeline/skills/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/extract.py
      - pipeline/tracking
      - pipeline/transfer/__init__.py
      - pipeline/transfer/order.py
      - conf/study_jobs/extract.yaml
      - artifacts/train/${item.arena}
    params:
      - conf/study.yaml:
          - seeds
      - conf/extract.yaml:
      - conf/skill/${item.skill}.yaml:
      - conf/arena/${item.arena}.yaml:
      - conf/agent/${item.agent}.yaml:
      - conf/robot/default.yaml:
      - conf/rf/universal.yaml:
      - conf/experiment/${experiment}.yaml:
    outs:
      - artifacts/extract/${item.arena}-${item.agent}-${item.skill}

  retrain:                   # pi_M' from scratch on the skill MDP M', every seed x both exit
    matrix:                  # rules: one Hydra multirun, its jobs run as Ray tasks (both cores)
      arena: ${arenas}
      agent: ${skill_agents}
      skill: ${skills}
    cmd: >-
      python -m pipeline.stages.retrain --multirun hydra/launcher=ray +study_jobs=retrain
      +hydra.launcher.ray.init.include_dashboard=false
      arena=${item.arena} agent=${item.agent}
      skill=${item.skill} experiment=${experiment} tracking.sweep_id=study-${name}
      'extract_dir=artifacts/extract/${item.arena}-${item.agent}-${item.skill}/seed\${seed}'
      'out_dir=artifacts/retrain/${item.arena}-${item.agent}-${item.skill}/\${rule}-seed\${seed}'
      hydra.sweep.dir=runs/study/retrain/${item.arena}-${item.agent}-${item.skill}
    deps:
      - pipeline/__init__.py
      - pipeline/agents/__init__.py
      - pipeline/agents/base.py
      - pipeline/agents/dqn
      - pipeline/agents/learner_config.py
      - pipeline/agents/learning.py
      - pipeline/agents/limits.py
      - pipeline/agents/registry.py
      - pipeline/agents/tabular
      - pipeline/arena/__init__.py
      - pipeline/arena/core.py
      - pipeline/arena/discretise.py
      - pipeline/arena/episodes.py
      - pipeline/arena/evaluate.py
      - pipeline/arena/figures.py
      - pipeline/arena/gym_env.py
      - pipeline/arena/layout.py
      - pipeline/arena/probe.py
      - pipeline/arena/registration.py
      - pipeline/arena/robot.py
      - pipeline/arena/schema.py
      - pipeline/arena/torchrl_env.py
      - pipeline/arena/vector_env.py
      - pipeline/core
      - pipeline/design/__init__.py
      - pipeline/design/family.py
      - pipeline/design/family_env.py
      - pipeline/design/generators.py
      - pipeline/design/reach.py
      - pipeline/design/registration.py
      - pipeline/mdp/__init__.py
      - pipeline/mdp/_matrix.py
      - pipeline/mdp/estimate.py
      - pipeline/mdp/finite.py
      - pipeline/mdp/rules.py
      - pipeline/mdp/skill.py
      - pipeline/report/__init__.py
      - pipeline/report/headlines.py
      - pipeline/rewards
      - pipeline/runtime/__init__.py
      - pipeline/runtime/lifecycle.py
      - pipeline/runtime/schema.py
      - pipeline/runtime/skill_inputs.py
      - pipeline/runtime/stage_help.py
      - pipeline/runtime/sweep.py
      - pipeline/skills/__init__.py
      - pipeline/skills/env.py
      - pipeline/skills/exits.py
      - pipeline/skills/experience.py
      - pipeline/skills/h2/__init__.py
      - pipeline/skills/h2/calibration.py
      - pipeline/skills/h2/checks.py
      - pipeline/skills/h2/measures.py
      - pipeline/skills/h2/oracle.py
      - pipeline/skills/h2/unit.py
      - pipeline/skills/h2/verdict.py
      - pipeline/skills/kept.py
      - pipeline/skills/predicate.py
      - pipeline/skills/rf.py
      - pipeline/skills/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/retrain.py
      - pipeline/tracking
      - pipeline/transfer/__init__.py
      - pipeline/transfer/order.py
      - conf/retrain_agent        # the budget on M' of agents that have one (dqn)
      - conf/study_jobs/retrain.yaml
      - artifacts/extract/${item.arena}-${item.agent}-${item.skill}
    params:
      - conf/study.yaml:
          - seeds
      - conf/retrain.yaml:
      - conf/skill/${item.skill}.yaml:
      - conf/arena/${item.arena}.yaml:
      - conf/agent/${item.agent}.yaml:
      - conf/robot/default.yaml:
      - conf/rf/universal.yaml:
      - conf/experiment/${experiment}.yaml:
    outs:
      - artifacts/retrain/${item.arena}-${item.agent}-${item.skill}

  verify:                    # Hypothesis 2: pi_M' against pi_M on the skill, both rules, every
    matrix:                  # unit (a seed and its noise floor, pi_M of another seed): one
      arena: ${arenas}       # Hydra multirun, its jobs run as Ray tasks (both cores)
      agent: ${skill_agents}
      skill: ${skills}
    cmd: >-
      python -m pipeline.stages.verify --multirun hydra/launcher=ray +study_jobs=verify
      +hydra.launcher.ray.init.include_dashboard=false
      arena=${item.arena} agent=${item.agent}
      skill=${item.skill} experiment=${experiment} tracking.sweep_id=study-${name}
      'train_dir=artifacts/train/${item.arena}/${item.agent}-seed\${seed}'
      'extract_dir=artifacts/extract/${item.arena}-${item.agent}-${item.skill}/seed\${seed}'
      'retrain_dirs.paper=artifacts/retrain/${item.arena}-${item.agent}-${item.skill}/paper-seed\${seed}'
      'retrain_dirs.exit_value=artifacts/retrain/${item.arena}-${item.agent}-${item.skill}/exit_value-seed\${seed}'
      'reference_train_dir=artifacts/train/${item.arena}/${item.agent}-seed\${reference_seed}'
      'out_dir=artifacts/verify/${item.arena}-${item.agent}-${item.skill}/seed\${seed}'
      hydra.sweep.dir=runs/study/verify/${item.arena}-${item.agent}-${item.skill}
    deps:
      - pipeline/__init__.py
      - pipeline/agents/__init__.py
      - pipeline/agents/base.py
      - pipeline/agents/dqn
      - pipeline/agents/learner_config.py
      - pipeline/agents/learning.py
      - pipeline/agents/limits.py
      - pipeline/agents/registry.py
      - pipeline/agents/tabular
      - pipeline/arena/__init__.py
      - pipeline/arena/core.py
      - pipeline/arena/discretise.py
      - pipeline/arena/episodes.py
      - pipeline/arena/evaluate.py
      - pipeline/arena/figures.py
      - pipeline/arena/gym_env.py
      - pipeline/arena/layout.py
      - pipeline/arena/probe.py
      - pipeline/arena/registration.py
      - pipeline/arena/robot.py
      - pipeline/arena/schema.py
      - pipeline/arena/torchrl_env.py
      - pipeline/arena/vector_env.py
      - pipeline/core
      - pipeline/design/__init__.py
      - pipeline/design/family.py
      - pipeline/design/family_env.py
      - pipeline/design/generators.py
      - pipeline/design/reach.py
      - pipeline/design/registration.py
      - pipeline/mdp/__init__.py
      - pipeline/mdp/_matrix.py
      - pipeline/mdp/estimate.py
      - pipeline/mdp/finite.py
      - pipeline/mdp/rules.py
      - pipeline/mdp/skill.py
      - pipeline/report/__init__.py
      - pipeline/report/headlines.py
      - pipeline/rewards
      - pipeline/runtime/__init__.py
      - pipeline/runtime/lifecycle.py
      - pipeline/runtime/schema.py
      - pipeline/runtime/skill_inputs.py
      - pipeline/runtime/stage_help.py
      - pipeline/runtime/sweep.py
      - pipeline/skills/__init__.py
      - pipeline/skills/env.py
      - pipeline/skills/exits.py
      - pipeline/skills/experience.py
      - pipeline/skills/h2/__init__.py
      - pipeline/skills/h2/calibration.py
      - pipeline/skills/h2/checks.py
      - pipeline/skills/h2/measures.py
      - pipeline/skills/h2/oracle.py
      - pipeline/skills/h2/unit.py
      - pipeline/skills/h2/verdict.py
      - pipeline/skills/kept.py
      - pipeline/skills/predicate.py
      - pipeline/skills/rf.py
      - pipeline/skills/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/verify.py
      - pipeline/tracking
      - pipeline/transfer/__init__.py
      - pipeline/transfer/order.py
      - conf/study_jobs/verify.yaml
      - artifacts/train/${item.arena}
      - artifacts/extract/${item.arena}-${item.agent}-${item.skill}
      - artifacts/retrain/${item.arena}-${item.agent}-${item.skill}
    params:
      - conf/study.yaml:
          - units
      - conf/verify.yaml:       # what a unit measures (the verdict's blocks: the report stage)
          - seed
          - train_dir
          - extract_dir
          - retrain_dirs
          - reference_train_dir
          - reference_seed
          - out_dir
          - eval
          - h2
      - conf/skill/${item.skill}.yaml:
      - conf/arena/${item.arena}.yaml:
      - conf/agent/${item.agent}.yaml:
      - conf/robot/default.yaml:
      - conf/rf/universal.yaml:
      - conf/experiment/${experiment}.yaml:
    outs:
      - artifacts/verify/${item.arena}-${item.agent}-${item.skill}

  transfer:                  # every policy (every seed) in every arena; the order over arenas
    cmd: >-
      python -m pipeline.stages.transfer experiment=${experiment} tracking.sweep_id=study-${name}
      out_dir=artifacts/transfer
    deps:
      - pipeline/__init__.py
      - pipeline/agents/__init__.py
      - pipeline/agents/base.py
      - pipeline/agents/dqn
      - pipeline/agents/learner_config.py
      - pipeline/agents/learning.py
      - pipeline/agents/limits.py
      - pipeline/agents/registry.py
      - pipeline/agents/tabular
      - pipeline/arena/__init__.py
      - pipeline/arena/core.py
      - pipeline/arena/discretise.py
      - pipeline/arena/episodes.py
      - pipeline/arena/evaluate.py
      - pipeline/arena/figures.py
      - pipeline/arena/gym_env.py
      - pipeline/arena/layout.py
      - pipeline/arena/probe.py
      - pipeline/arena/registration.py
      - pipeline/arena/robot.py
      - pipeline/arena/schema.py
      - pipeline/arena/torchrl_env.py
      - pipeline/arena/vector_env.py
      - pipeline/core
      - pipeline/design/__init__.py
      - pipeline/design/family.py
      - pipeline/design/family_env.py
      - pipeline/design/generators.py
      - pipeline/design/reach.py
      - pipeline/design/registration.py
      - pipeline/mdp/__init__.py
      - pipeline/mdp/_matrix.py
      - pipeline/mdp/estimate.py
      - pipeline/mdp/finite.py
      - pipeline/mdp/rules.py
      - pipeline/mdp/skill.py
      - pipeline/report/__init__.py
      - pipeline/report/headlines.py
      - pipeline/report/tables.py
      - pipeline/rewards
      - pipeline/runtime/__init__.py
      - pipeline/runtime/lifecycle.py
      - pipeline/runtime/schema.py
      - pipeline/runtime/stage_help.py
      - pipeline/runtime/sweep.py
      - pipeline/skills/__init__.py
      - pipeline/skills/env.py
      - pipeline/skills/exits.py
      - pipeline/skills/experience.py
      - pipeline/skills/h2/__init__.py
      - pipeline/skills/h2/calibration.py
      - pipeline/skills/h2/checks.py
      - pipeline/skills/h2/measures.py
      - pipeline/skills/h2/oracle.py
      - pipeline/skills/h2/verdict.py
      - pipeline/skills/predicate.py
      - pipeline/skills/rf.py
      - pipeline/skills/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/transfer.py
      - pipeline/tracking
      - pipeline/transfer/__init__.py
      - pipeline/transfer/matrix.py
      - pipeline/transfer/order.py
      - pipeline/transfer/order_report.py
      - conf/arena
      - artifacts/train
    params:
      - conf/transfer.yaml:
      - conf/study.yaml:
      - conf/experiment/${experiment}.yaml:
    outs:
      - artifacts/transfer

  report:                    # reports/index.md: Fig. 1-3, tables, transfer matrix, order, H2 verdict
    cmd: >-
      python -m pipeline.stages.report experiment=${experiment} tracking.sweep_id=study-${name}
      out_dir=reports
    deps:
      - pipeline/__init__.py
      - pipeline/agents/__init__.py
      - pipeline/agents/base.py
      - pipeline/agents/dqn
      - pipeline/agents/learner_config.py
      - pipeline/agents/learning.py
      - pipeline/agents/limits.py
      - pipeline/agents/registry.py
      - pipeline/agents/tabular
      - pipeline/arena/__init__.py
      - pipeline/arena/core.py
      - pipeline/arena/discretise.py
      - pipeline/arena/episodes.py
      - pipeline/arena/evaluate.py
      - pipeline/arena/figures.py
      - pipeline/arena/gym_env.py
      - pipeline/arena/layout.py
      - pipeline/arena/probe.py
      - pipeline/arena/registration.py
      - pipeline/arena/robot.py
      - pipeline/arena/schema.py
      - pipeline/arena/torchrl_env.py
      - pipeline/arena/vector_env.py
      - pipeline/core
      - pipeline/design/__init__.py
      - pipeline/design/family.py
      - pipeline/design/family_env.py
      - pipeline/design/generators.py
      - pipeline/design/reach.py
      - pipeline/design/registration.py
      - pipeline/mdp/__init__.py
      - pipeline/mdp/_matrix.py
      - pipeline/mdp/estimate.py
      - pipeline/mdp/finite.py
      - pipeline/mdp/rules.py
      - pipeline/mdp/skill.py
      - pipeline/report
      - pipeline/rewards
      - pipeline/runtime/__init__.py
      - pipeline/runtime/lifecycle.py
      - pipeline/runtime/schema.py
      - pipeline/runtime/stage_help.py
      - pipeline/runtime/sweep.py
      - pipeline/skills/__init__.py
      - pipeline/skills/env.py
      - pipeline/skills/exits.py
      - pipeline/skills/experience.py
      - pipeline/skills/figures.py
      - pipeline/skills/h2/__init__.py
      - pipeline/skills/h2/calibration.py
      - pipeline/skills/h2/checks.py
      - pipeline/skills/h2/measures.py
      - pipeline/skills/h2/oracle.py
      - pipeline/skills/h2/verdict.py
      - pipeline/skills/predicate.py
      - pipeline/skills/rf.py
      - pipeline/skills/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/report.py
      - pipeline/tracking
      - pipeline/transfer/__init__.py
      - pipeline/transfer/order.py
      - pipeline/transfer/order_report.py
      - conf/arena                # Fig. 1 draws the layouts
      - artifacts/train
      - artifacts/extract
      - artifacts/verify
      - artifacts/transfer
    params:
      - conf/report.yaml:
      - conf/verify.yaml:       # its verdict block: the thresholds and margins
      - conf/extract.yaml:      # its figure block: Fig. 3 draws figure.max_dots exits a panel
      - conf/study.yaml:
      - conf/rf/universal.yaml:
      - conf/experiment/${experiment}.yaml:
    outs:
      - reports

# `dvc metrics show`: the default study's runs (a smaller study shows "-" for the rest).
metrics:
  - reports/summary.json
  - artifacts/train/obstacles/qlearning-seed0/metrics.json
  - artifacts/train/wall_hole/qlearning-seed0/metrics.json
  - artifacts/train/corridor/qlearning-seed0/metrics.json
  - artifacts/train/obstacles/dqn-seed0/metrics.json
  - artifacts/train/wall_hole/dqn-seed0/metrics.json
  - artifacts/train/corridor/dqn-seed0/metrics.json
  - artifacts/verify/obstacles-qlearning-near_obstacle/seed0/verify.json
  - artifacts/verify/wall_hole-qlearning-near_obstacle/seed0/verify.json
  - artifacts/verify/corridor-qlearning-near_obstacle/seed0/verify.json
  - artifacts/verify/obstacles-dqn-near_obstacle/seed0/verify.json
  - artifacts/verify/wall_hole-dqn-near_obstacle/seed0/verify.json
  - artifacts/verify/corridor-dqn-near_obstacle/seed0/verify.json

# `dvc plots show` -> dvc_plots/index.html, offline (the page and the templates: .dvc/plots/).
# The learning curves: one plot per agent (its own step axis) over every arena and seed of
# conf/study.yaml, a colour per run (a smaller study shows only the runs it has).
plots:
  - learning_curves_qlearning:
      title: "Tabular Q-learning: training success rate (every arena and seed)"
      template: learning_curves
      x: step
      x_label: robot-steps
      y_label: success rate of the training episodes
      y:
        artifacts/train/obstacles/qlearning-seed0/learning_curve.csv: train/success_rate
        artifacts/train/obstacles/qlearning-seed1/learning_curve.csv: train/success_rate
        artifacts/train/obstacles/qlearning-seed2/learning_curve.csv: train/success_rate
        artifacts/train/wall_hole/qlearning-seed0/learning_curve.csv: train/success_rate
        artifacts/train/wall_hole/qlearning-seed1/learning_curve.csv: train/success_rate
        artifacts/train/wall_hole/qlearning-seed2/learning_curve.csv: train/success_rate
        artifacts/train/corridor/qlearning-seed0/learning_curve.csv: train/success_rate
        artifacts/train/corridor/qlearning-seed1/learning_curve.csv: train/success_rate
        artifacts/train/corridor/qlearning-seed2/learning_curve.csv: train/success_rate
  - learning_curves_dqn:
      title: "DQN: training success rate (every arena and seed)"
      template: learning_curves
      x: step
      x_label: robot-steps
      y_label: success rate of the training episodes
      y:
        artifacts/train/obstacles/dqn-seed0/learning_curve.csv: train/success_rate
        artifacts/train/obstacles/dqn-seed1/learning_curve.csv: train/success_rate
        artifacts/train/obstacles/dqn-seed2/learning_curve.csv: train/success_rate
        artifacts/train/wall_hole/dqn-seed0/learning_curve.csv: train/success_rate
        artifacts/train/wall_hole/dqn-seed1/learning_curve.csv: train/success_rate
        artifacts/train/wall_hole/dqn-seed2/learning_curve.csv: train/success_rate
        artifacts/train/corridor/dqn-seed0/learning_curve.csv: train/success_rate
        artifacts/train/corridor/dqn-seed1/learning_curve.csv: train/success_rate
        artifacts/train/corridor/dqn-seed2/learning_curve.csv: train/success_rate
  - agreement:
      title: "Hypothesis 2: learned agreement of pi_M' with pi_M (visited skill states)"
      template: agreement        # .dvc/plots/agreement.json: labels in full
      x: agreement_visited
      x_label: fraction of pi_M's skill visits where pi_M' takes pi_M's action
      y:
        reports/agreement.csv: case
  - reports/fig1_arenas.png
  - reports/fig2_trajectories.png
  - reports/fig3_skill_rf.png
  - reports/transfer.png
  - reports/order.png
