# Sampled: family gauntlet, seed 0, params {'count': 4, 'radius': 0.2, 'spacing': 1.1, 'jitter': 0.05, 'wall_y': 2.5, 'hole_width': 0.6, 'hole_offset': -1.0, 'width': 0.6, 'length': 1.4, 'funnel_angle': 32.9}
# (python -m pipeline.design.family)
name: gauntlet
copies: 64
boundary:
- 0.0
- 0.0
- 4.0
- 5.6
light:
- 2.0
- 5.2
start:
  x:
  - 0.4
  - 3.6
  y:
  - 0.3
  - 0.7
  yaw:
  - -3.14159
  - 3.14159
cylinders:
- centre:
  - 2.0313270239200274
  - 1.241275557727772
  radius: 0.2
- centre:
  - 3.110663577576718
  - 1.2229496560984
  radius: 0.2
- centre:
  - 1.454362499146542
  - 2.0135072423787768
  radius: 0.2
- centre:
  - 2.581585355412153
  - 1.920273850017015
  radius: 0.2
walls:
- start:
  - 0.0
  - 2.5
  end:
  - 0.7
  - 2.5
  thickness: 0.1
- start:
  - 1.3
  - 2.5
  end:
  - 4.0
  - 2.5
  thickness: 0.1
- start:
  - 0.0
  - 3.000220678523151
  end:
  - 1.7
  - 4.1
  thickness: 0.1
- start:
  - 4.0
  - 3.000220678523151
  end:
  - 2.3
  - 4.1
  thickness: 0.1
- start:
  - 1.7
  - 4.1
  end:
  - 1.7
  - 5.5
  thickness: 0.1
- start:
  - 2.3
  - 4.1
  end:
  - 2.3
  - 5.5
  thickness: 0.1
- start:
  - 1.65
  - 5.5
  end:
  - 2.3499999999999996
  - 5.5
  thickness: 0.1
