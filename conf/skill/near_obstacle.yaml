# "An obstacle is near" (the paper's Fig. 3 choice of S_skill): some proximity ray reads
# below `threshold` metres. On the tabular discretisation a ray is only known to be below
# `agent.near`, so `threshold` must equal the `near` of the Q-table's discretisation
# (the stages refuse any other value). Terminal states (light reached, boundary left) are
# never skill states.
name: near_obstacle
sensors: all          # indices into robot.sensor_angles, or `all`
threshold: 0.3        # metres
