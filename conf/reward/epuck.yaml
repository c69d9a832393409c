# Seed 001's e-puck reward table; the weights are the table's magnitudes and
# the readings come from our range sensors through rewards.epuck.range_to_reading.
_target_: rewards.epuck.epuck_reward
target_reward: 10.0
timeout_penalty: 10.0
spin_penalty: 1.0
receding_penalty: 1.0
sensor_near_penalty: 1.0
sensor_far_penalty: 0.5
time_penalty: 1.0
collision_penalty: 0.0      # the table has no collision row
window: 10                  # "for more than 10 steps"
step_limit: 6000
target_radius: 0.1
action_threshold: 1.5
action_norm: l1             # l1 | l2 | max
near_reading: 500.0
far_reading: 100.0
max_reading: 4095.0
reading_exponent: 1.0       # 1 = linear range -> reading
