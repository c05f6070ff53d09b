# No obstacles: the general task alone. Leaving the boundary ends the episode with -1
# (K_max = 6 m > 4.3 m, the light's distance to the farthest corner).
name: open
copies: 64
boundary: [0.0, 0.0, 4.0, 4.0]
light: [2.0, 3.5]
start:
  x: [0.4, 3.6]
  y: [0.3, 0.8]
  yaw: [-3.14159, 3.14159]
cylinders: []
walls: []
