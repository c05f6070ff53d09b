# "An obstacle is ahead": one of the three forward rays (straight ahead, +-40 degrees; see
# conf/robot/default.yaml) reads below `threshold` metres. A subset of near_obstacle: the
# moments where the policy must turn away or follow a wall, not just pass beside it.
# `threshold` must equal the `near` of the Q-table's discretisation.
name: obstacle_ahead
sensors: [0, 1, 2]    # indices into robot.sensor_angles, or `all`
threshold: 0.3        # metres
