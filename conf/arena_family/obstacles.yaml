# Round obstacles on a staggered lattice between the start band and the light: the family
# of the paper's Fig. 1a (conf/arena/obstacles.yaml). At the defaults the lattice has the
# paper arena's seven sites (rows 0.77 m apart instead of 0.8 / 0.7), each moved by at
# most `jitter`. python -m pipeline.design.family params obstacles lists the ranges.
# Units: metres. The boundary, start region and light are the paper arena's; k_max = 6 m
# exceeds the light's distance to the farthest corner (checked for every sample).
name: obstacles
generator: obstacles          # pipeline/design/generators.py
copies: 64
boundary: [0.0, 0.0, 4.0, 4.0]
start:
  x: [0.4, 3.6]
  y: [0.3, 0.8]
  yaw: [-3.14159, 3.14159]
resolution: 0.02              # cell side of the reachability check (pipeline/design/reach.py)
fixed:                        # settings of the generator that no sweep changes
  light: [2.0, 3.5]
  field_x: [0.6, 3.4]         # lattice sites lie in this box ...
  field_y: [1.5, 3.4]
  row_pitch: 0.7              # ... rows row_pitch x spacing apart, every other one shifted
  light_clearance: 0.4        # sites whose cylinder comes nearer the light are left out
params:                       # what a sweep may change: [low, high] and the default
  count: {low: 0, high: 14, default: 7, integer: true}   # cylinders (on sites picked by the seed)
  radius: {low: 0.1, high: 0.4, default: 0.25}           # of every cylinder
  spacing: {low: 0.7, high: 1.6, default: 1.1}           # between sites of a row
  jitter: {low: 0.0, high: 0.2, default: 0.05}           # each centre moves by up to this in x and y
