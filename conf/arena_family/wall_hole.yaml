# A full-width wall with one hole, the light off the hole's line: the family of the
# paper's Fig. 1b (conf/arena/wall_hole.yaml, which the defaults rebuild). Holes narrower
# than the robot's diameter (plus one grid cell) are refused as unsolvable. Units: metres.
name: wall_hole
generator: wall_hole
copies: 64
boundary: [0.0, 0.0, 4.0, 4.0]
start:
  x: [0.4, 3.6]
  y: [0.3, 1.0]
  yaw: [-3.14159, 3.14159]
resolution: 0.02
fixed:
  thickness: 0.1
  light_y: 3.3
  light_margin: 0.3           # the light stays this far inside the boundary's sides
params:
  wall_y: {low: 1.4, high: 2.8, default: 2.0}            # height of the wall's centre line
  hole_width: {low: 0.1, high: 1.5, default: 0.5}
  hole_offset: {low: -1.9, high: 1.9, default: -0.95}    # hole centre x - boundary middle (clipped)
  light_offset: {low: -3.0, high: 3.0, default: 1.95}    # light x - hole centre x (clipped)
