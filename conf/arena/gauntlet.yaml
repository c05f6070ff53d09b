# Sampled: family gauntlet, seed 0, params {'count': 3, 'radius': 0.22, 'spacing': 1.1, 'jitter': 0.05, 'wall_y': 1.75, 'hole_width': 0.5, 'hole_offset': -0.95, 'width': 0.6, 'length': 1.2, 'funnel_angle': 32.9}
# (python -m pipeline.design.family)
name: gauntlet
copies: 64
boundary:
- 0.0
- 0.0
- 4.0
- 4.4
light:
- 2.0
- 4.0
start:
  x:
  - 0.4
  - 3.6
  y:
  - 0.2
  - 0.5
  yaw:
  - -3.14159
  - 3.14159
cylinders:
- centre:
  - 0.8540973523936194
  - 0.9016527635528528
  radius: 0.22
- centre:
  - 2.0313270239200274
  - 0.9912755577277721
  radius: 0.22
- centre:
  - 3.110663577576718
  - 0.9729496560983998
  radius: 0.22
walls:
- start:
  - 0.0
  - 1.75
  end:
  - 0.8
  - 1.75
  thickness: 0.1
- start:
  - 1.3
  - 1.75
  end:
  - 4.0
  - 1.75
  thickness: 0.1
- start:
  - 0.15423534812680462
  - 2.1
  end:
  - 1.7
  - 3.0999999999999996
  thickness: 0.1
- start:
  - 3.8457646518731954
  - 2.1
  end:
  - 2.3
  - 3.0999999999999996
  thickness: 0.1
- start:
  - 1.7
  - 3.0999999999999996
  end:
  - 1.7
  - 4.3
  thickness: 0.1
- start:
  - 2.3
  - 3.0999999999999996
  end:
  - 2.3
  - 4.3
  thickness: 0.1
- start:
  - 1.65
  - 4.3
  end:
  - 2.3499999999999996
  - 4.3
  thickness: 0.1
