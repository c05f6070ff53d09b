# A funnel into a straight corridor closed at its far end, the light inside it: the
# family of the paper's Fig. 1c (conf/arena/corridor.yaml, which the defaults rebuild to
# within 1 mm). Units: metres and degrees.
name: corridor
generator: corridor
copies: 64
boundary: [0.0, 0.0, 4.0, 4.0]
start:
  x: [0.5, 3.5]
  y: [0.2, 0.6]
  yaw: [-3.14159, 3.14159]
resolution: 0.02
fixed:
  thickness: 0.1
  end_y: 3.8                  # the corridor's closed end
  light_depth: 0.3            # the light sits this far before it, on the corridor's axis
  funnel_floor: 0.9           # funnel walls stop at this height or at the boundary's side
params:
  width: {low: 0.35, high: 1.4, default: 0.6}            # between the corridor walls' centre lines
  length: {low: 0.6, high: 2.8, default: 1.8}
  funnel_angle: {low: 10.0, high: 60.0, default: 32.9}   # funnel walls' slope from the horizontal
