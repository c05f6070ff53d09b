# Every skill on the way to the light: a lattice of round obstacles above the start band,
# a full-width wall with one hole, and a funnel into a corridor closed at its far end with
# the light inside it (the skills of Fig. 1a, 1b and 1c in a row). The boundary is 4 x 5.6 m:
# the light (2.0, 5.2) is 5.57 m from the farthest corner, below k_max = 6 m, and at 5 cm
# a tick the shortest way from the start band is about 110 of the 500 ticks.
# Units: metres and degrees.
name: gauntlet
generator: gauntlet
copies: 64
boundary: [0.0, 0.0, 4.0, 5.6]
start:
  x: [0.4, 3.6]
  y: [0.3, 0.7]
  yaw: [-3.14159, 3.14159]
resolution: 0.02
fixed:
  thickness: 0.1
  field_x: [0.6, 3.4]         # lattice sites lie in this box ...
  field_y0: 1.2               # ... from this row up to field_gap below the wall
  field_gap: 0.45
  row_pitch: 0.7
  light_clearance: 0.4
  funnel_gap: 0.45            # the funnel's feet stop this far above the wall
  end_y: 5.5                  # the corridor's closed end
  light_depth: 0.3            # the light sits this far before it, on the corridor's axis
params:
  count: {low: 2, high: 5, default: 4, integer: true}     # cylinders of the field (<= the lattice's sites)
  radius: {low: 0.1, high: 0.3, default: 0.2}
  spacing: {low: 0.8, high: 1.6, default: 1.1}
  jitter: {low: 0.0, high: 0.1, default: 0.05}
  wall_y: {low: 2.3, high: 2.7, default: 2.5}             # height of the wall's centre line
  hole_width: {low: 0.4, high: 1.0, default: 0.6}
  hole_offset: {low: -1.5, high: 1.5, default: -1.0}      # hole centre x - boundary middle
  width: {low: 0.5, high: 1.0, default: 0.6}              # corridor, between its walls' centre lines
  length: {low: 1.0, high: 1.8, default: 1.4}
  funnel_angle: {low: 20.0, high: 45.0, default: 32.9}    # funnel walls' slope from the horizontal
