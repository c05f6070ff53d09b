# Designed for suite heldout: family obstacles, params {'count': 8, 'jitter': 0.1277, 'radius': 0.2578, 'spacing': 0.8974}
# suite success rate 0.545 in the search (its trial 25, training seed 0: docs/environments.md)
# (python -m pipeline.stages.design -m, pipeline/stages/design_report.py)
name: designed-heldout
copies: 64
boundary:
- 0.0
- 0.0
- 4.0
- 4.0
light:
- 2.0
- 3.5
start:
  x:
  - 0.4
  - 3.6
  y:
  - 0.3
  - 0.8
  yaw:
  - -3.14159
  - 3.14159
cylinders:
- centre:
  - 1.1137460910030499
  - 1.6110941440599136
  radius: 0.25782059921806455
- centre:
  - 2.9780454341462588
  - 1.3730261039837952
  radius: 0.25782059921806455
- centre:
  - 0.7451717828864168
  - 2.0090781643633147
  radius: 0.25782059921806455
- centre:
  - 1.6099449789179703
  - 2.0453552281712777
  radius: 0.25782059921806455
- centre:
  - 3.4388264880519444
  - 2.1387623433160403
  radius: 0.25782059921806455
- centre:
  - 1.9488571675207307
  - 2.7366092124186925
  radius: 0.25782059921806455
- centre:
  - 0.5334680766552623
  - 3.2885882352317366
  radius: 0.25782059921806455
- centre:
  - 3.38965840236471
  - 3.4221104201210086
  radius: 0.25782059921806455
walls: []
