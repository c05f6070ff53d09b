# Sampled: family obstacles_wall, seed 0, params {'count': 4, 'radius': 0.2, 'spacing': 1.1, 'jitter': 0.05, 'wall_y': 2.7, 'hole_width': 0.5, 'hole_offset': 0.0, 'light_offset': 1.2}
# (python -m pipeline.design.family)
name: sample-obstacles_wall-0
copies: 64
boundary:
- 0.0
- 0.0
- 4.0
- 4.0
light:
- 3.2
- 3.4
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
  - 2.0313270239200274
  - 1.3912755577277722
  radius: 0.2
- centre:
  - 3.110663577576718
  - 1.3729496560984
  radius: 0.2
- centre:
  - 1.454362499146542
  - 2.163507242378777
  radius: 0.2
- centre:
  - 2.581585355412153
  - 2.070273850017015
  radius: 0.2
walls:
- start:
  - 0.0
  - 2.7
  end:
  - 1.75
  - 2.7
  thickness: 0.1
- start:
  - 2.25
  - 2.7
  end:
  - 4.0
  - 2.7
  thickness: 0.1
