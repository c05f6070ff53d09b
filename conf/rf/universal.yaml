# The universal reinforcement function (eq. 1 of the paper), the same in every arena:
#   +100 when light_dist <= k_min, -1 when light_dist >= k_max, 0 otherwise.
# An episode terminates at the light (light_dist <= k_min) or when the robot leaves the
# arena boundary, which pays the same -1 as "too far". Episodes are truncated (not
# terminated) after max_steps ticks.
k_min: 0.2
k_max: 6.0
max_steps: 500
