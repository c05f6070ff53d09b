# Round obstacles between the start band and the light (the paper's Fig. 1a).
# Units: metres, radians. The boundary is the "too far" border of the universal RF:
# leaving it ends the episode with -1 (K_max = 6 m exceeds the 5.2 m from the light to
# the farthest corner, so inside the boundary eq. 1 never pays -1 on its own).
name: obstacles
copies: 64            # K arena copies per PyBullet client (batched core)
boundary: [0.0, 0.0, 4.0, 4.0]      # xmin, ymin, xmax, ymax
light: [2.0, 3.5]
start:                # start poses are drawn uniformly from this region
  x: [0.4, 3.6]
  y: [0.3, 0.8]
  yaw: [-3.14159, 3.14159]
cylinders:
  - {centre: [0.9, 1.5], radius: 0.25}
  - {centre: [2.0, 1.5], radius: 0.25}
  - {centre: [3.1, 1.5], radius: 0.25}
  - {centre: [1.45, 2.3], radius: 0.25}
  - {centre: [2.55, 2.3], radius: 0.25}
  - {centre: [0.9, 3.0], radius: 0.25}
  - {centre: [3.1, 3.0], radius: 0.25}
walls: []
