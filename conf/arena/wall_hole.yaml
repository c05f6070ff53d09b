# A full-width wall with a 0.5 m hole; the light is NOT in line with the hole (Fig. 1b).
# The wall meets the boundary on both sides: the only way to the light is the hole.
# Leaving the boundary ends the episode with -1 (K_max = 6 m > 3.7 m, the light's
# distance to the farthest corner).
name: wall_hole
copies: 64
boundary: [0.0, 0.0, 4.0, 4.0]
light: [3.0, 3.3]
start:
  x: [0.4, 3.6]
  y: [0.3, 1.0]
  yaw: [-3.14159, 3.14159]
cylinders: []
walls:                # rectangles: centre line from `start` to `end`, full `thickness`
  - {start: [0.0, 2.0], end: [0.8, 2.0], thickness: 0.1}
  - {start: [1.3, 2.0], end: [4.0, 2.0], thickness: 0.1}
