# The mixed family: a lattice of round obstacles in front of a wall with a hole, the light
# behind the wall. Both skills of Fig. 1a and 1b in one arena. Units: metres.
name: obstacles_wall
generator: obstacles_wall
copies: 64
boundary: [0.0, 0.0, 4.0, 4.0]
start:
  x: [0.4, 3.6]
  y: [0.3, 0.8]
  yaw: [-3.14159, 3.14159]
resolution: 0.02
fixed:
  thickness: 0.1
  light_y: 3.4
  light_margin: 0.3
  field_x: [0.6, 3.4]
  field_y0: 1.35              # the lattice's first row; the last lies field_gap below the wall
  field_gap: 0.5
  row_pitch: 0.7
  light_clearance: 0.4
params:
  count: {low: 0, high: 10, default: 4, integer: true}
  radius: {low: 0.1, high: 0.35, default: 0.2}
  spacing: {low: 0.7, high: 1.6, default: 1.1}
  jitter: {low: 0.0, high: 0.15, default: 0.05}
  wall_y: {low: 2.2, high: 2.9, default: 2.7}
  hole_width: {low: 0.1, high: 1.5, default: 0.5}
  hole_offset: {low: -1.9, high: 1.9, default: 0.0}
  light_offset: {low: -3.0, high: 3.0, default: 1.2}
