# Every skill on the way to the light: round obstacles above the start band, a full-width
# wall with one hole, and a funnel into a corridor closed at its far end with the light
# inside it (the skills of Fig. 1a, 1b and 1c in a row). The boundary is 4 x 4.4 m, the size
# of the paper arenas plus the corridor: the light (2.0, 4.0) is 4.5 m from the farthest
# corner, below k_max = 6 m, and the start band about 3.6 m from it (72 forward moves of
# the 500 ticks). Units: metres and degrees.
name: gauntlet
generator: gauntlet
copies: 64
boundary: [0.0, 0.0, 4.0, 4.4]
start:
  x: [0.4, 3.6]
  y: [0.2, 0.5]
  yaw: [-3.14159, 3.14159]
resolution: 0.02
fixed:
  thickness: 0.1
  field_x: [0.6, 3.4]         # lattice sites lie in this box ...
  field_y0: 0.95              # ... in rows from this height up to field_gap below the wall
  field_gap: 0.4
  row_pitch: 0.7
  light_clearance: 0.4
  funnel_gap: 0.35            # the funnel's walls stop this far above the wall
  end_y: 4.3                  # the corridor's closed end
  light_depth: 0.3            # the light sits this far before it, on the corridor's axis
params:
  count: {low: 2, high: 3, default: 3, integer: true}     # cylinders (one lattice row)
  radius: {low: 0.15, high: 0.3, default: 0.22}
  spacing: {low: 0.9, high: 1.4, default: 1.1}
  jitter: {low: 0.0, high: 0.1, default: 0.05}
  wall_y: {low: 1.6, high: 1.9, default: 1.75}            # height of the wall's centre line
  hole_width: {low: 0.4, high: 0.8, default: 0.5}
  hole_offset: {low: -1.5, high: 1.5, default: -0.95}     # hole centre x - boundary middle
  width: {low: 0.5, high: 0.9, default: 0.6}              # corridor, between its walls' centre lines
  length: {low: 0.8, high: 1.4, default: 1.2}
  funnel_angle: {low: 20.0, high: 40.0, default: 32.9}    # funnel walls' slope from the horizontal
