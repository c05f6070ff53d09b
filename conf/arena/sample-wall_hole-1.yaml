# Sampled: family wall_hole, seed 1, params {'wall_y': 2.4, 'hole_width': 0.5, 'hole_offset': 0.95, 'light_offset': -1.95}
# (python -m pipeline.design.family)
name: sample-wall_hole-1
copies: 64
boundary:
- 0.0
- 0.0
- 4.0
- 4.0
light:
- 1.0000000000000002
- 3.3
start:
  x:
  - 0.4
  - 3.6
  y:
  - 0.3
  - 1.0
  yaw:
  - -3.14159
  - 3.14159
cylinders: []
walls:
- start:
  - 0.0
  - 2.4
  end:
  - 2.7
  - 2.4
  thickness: 0.1
- start:
  - 3.2
  - 2.4
  end:
  - 4.0
  - 2.4
  thickness: 0.1
