# Skills as options on top of the study (docs/hierarchy.md): `dvc repro hierarchy/dvc.yaml`
# (after the study's `dvc repro`; it reproduces whatever of the study it reads first). A
# pipeline of its own, not part of the study's `dvc repro`: at the measurement's size its
# runs take longer than a quarter of the study. Every stage runs from the repository root
# (wdir), so its paths read like the study's; settings: conf/hierarchy.yaml (its `size`:
# full or smoke). Each stage runs the seeds of one learner, `jobs` at a time, learning then
# scoring on the held-out suite; the report stage summarises them into artifacts/hierarchy/report/.
stages:
  options:                   # a high level over the study's skills as options: pi_M' (options)
    matrix:                  # or pi_M (options_pi_m) of each skill arena
      learner: [options, options_pi_m]
    wdir: ..
    cmd: python -m pipeline.hierarchy run ${item.learner}
    deps:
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
      - pipeline/design/suite.py
      - pipeline/factors/__init__.py
      - pipeline/factors/jobs.py
      - pipeline/factors/settings.py
      - pipeline/hierarchy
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
      - artifacts/train        # the study's pi_M
      - artifacts/retrain      # the study's pi_M'
      - conf/agent/qlearning.yaml   # the high level's settings and states
      - conf/arena/gauntlet.yaml
      - conf/arena_family/gauntlet.yaml   # the held-out suite's layouts
      - conf/robot
      - conf/rf
      - conf/skill
      - conf/suite/gauntlet.yaml
      - conf/suite/gauntlet-smoke.yaml
    params:
      - conf/hierarchy.yaml:
    outs:
      - artifacts/hierarchy/${item.learner}

  flat:                      # the baselines: the train stage from scratch, same budget and starts
    matrix:
      learner: [flat_qlearning, flat_dqn]
    wdir: ..
    cmd: python -m pipeline.hierarchy run ${item.learner}
    deps:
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
      - pipeline/design/suite.py
      - pipeline/factors/__init__.py
      - pipeline/factors/jobs.py
      - pipeline/factors/settings.py
      - pipeline/hierarchy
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
      - conf/config.yaml       # the train stage's
      - conf/agent
      - conf/arena/gauntlet.yaml
      - conf/arena_family/gauntlet.yaml
      - conf/robot
      - conf/rf
      - conf/suite/gauntlet.yaml
      - conf/suite/gauntlet-smoke.yaml
    params:
      - conf/hierarchy.yaml:
    outs:
      - artifacts/hierarchy/${item.learner}

  zero_shot:                 # every pi_M of the study as it is, on the default gauntlet
    wdir: ..
    cmd: python -m pipeline.hierarchy run zero_shot
    deps:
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
      - pipeline/design/suite.py
      - pipeline/factors/__init__.py
      - pipeline/factors/jobs.py
      - pipeline/factors/settings.py
      - pipeline/hierarchy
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
      - artifacts/train
      - conf/agent/qlearning.yaml
      - conf/arena/gauntlet.yaml
      - conf/robot
      - conf/rf
    params:
      - conf/hierarchy.yaml:
    outs:
      - artifacts/hierarchy/zero_shot

  report:                    # the table, the curves and the choice map; summary.json's keys
    wdir: ..
    cmd: python -m pipeline.hierarchy report
    deps:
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
      - pipeline/design/suite.py
      - pipeline/factors/__init__.py
      - pipeline/factors/jobs.py
      - pipeline/factors/settings.py
      - pipeline/hierarchy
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
      - artifacts/hierarchy/options
      - artifacts/hierarchy/options_pi_m
      - artifacts/hierarchy/flat_qlearning
      - artifacts/hierarchy/flat_dqn
      - artifacts/hierarchy/zero_shot
      - artifacts/train
      - artifacts/retrain
    params:
      - conf/hierarchy.yaml:
    outs:
      - artifacts/hierarchy/report/hierarchy.md
      - artifacts/hierarchy/report/curves.png
      - artifacts/hierarchy/report/choices.png
    metrics:
      - artifacts/hierarchy/report/summary.json:
          cache: false
