# Sampled: family corridor, seed 2, params {'width': 1.0, 'length': 1.2, 'funnel_angle': 20.0}
# (python -m pipeline.design.family)
name: sample-corridor-2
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
  - 0.5
  - 3.5
  y:
  - 0.2
  - 0.6
  yaw:
  - -3.14159
  - 3.14159
cylinders: []
walls:
- start:
  - 0.0
  - 2.054044648600696
  end:
  - 1.5
  - 2.5999999999999996
  thickness: 0.1
- start:
  - 4.0
  - 2.054044648600696
  end:
  - 2.5
  - 2.5999999999999996
  thickness: 0.1
- start:
  - 1.5
  - 2.5999999999999996
  end:
  - 1.5
  - 3.8
  thickness: 0.1
- start:
  - 2.5
  - 2.5999999999999996
  end:
  - 2.5
  - 3.8
  thickness: 0.1
- start:
  - 1.45
  - 3.8
  end:
  - 2.55
  - 3.8
  thickness: 0.1
