# The round robot. Every action turns by `turn` (radians, ccw positive) and then moves
# `step` metres forward; a move that would make the robot overlap an obstacle or wall is
# refused by a PyBullet contact query (the robot turns but stays where it was).
radius: 0.1
step: 0.05
actions:              # index -> turn before moving (radians)
  - {name: forward, turn: 0.0}
  - {name: forward_left, turn: 0.4}
  - {name: forward_right, turn: -0.4}
# 9 proximity sensors 40 degrees apart around the body (radians relative to the heading,
# ccw positive); each reads the distance from the robot's surface to the first obstacle
# along its ray, `sensor_range` when nothing is within range.
sensor_angles: [0.0, 0.6981317, -0.6981317, 1.3962634, -1.3962634, 2.0943951, -2.0943951, 2.7925268, -2.7925268]
sensor_range: 1.0
