# A funnel into a straight 0.6 m corridor, closed at its far end, with the light at the
# end (Fig. 1c). The light is reachable only through the corridor. Leaving the boundary
# ends the episode with -1 (K_max = 6 m > 4.3 m, the light's distance to the farthest corner).
name: corridor
copies: 64
boundary: [0.0, 0.0, 4.0, 4.0]
light: [2.0, 3.5]
start:
  x: [0.5, 3.5]
  y: [0.2, 0.6]
  yaw: [-3.14159, 3.14159]
cylinders: []
walls:
  - {start: [0.0, 0.9], end: [1.7, 2.0], thickness: 0.1}   # funnel, left
  - {start: [4.0, 0.9], end: [2.3, 2.0], thickness: 0.1}   # funnel, right
  - {start: [1.7, 2.0], end: [1.7, 3.8], thickness: 0.1}   # corridor, left side
  - {start: [2.3, 2.0], end: [2.3, 3.8], thickness: 0.1}   # corridor, right side
  - {start: [1.65, 3.8], end: [2.35, 3.8], thickness: 0.1} # corridor end
