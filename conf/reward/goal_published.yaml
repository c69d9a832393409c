# Seed 000's reward as DRL-robot-navigation's get_reward computes it:
#   action[0]/2 - |action[1]|/2 - r3/2,  r3 = 1 - d_min if d_min < 1 m else 0
# from the commanded (v, omega) in [-1, 1], so use it with the goal env's action_mode=velocity.
_target_: rewards.goal.goal_reward
goal_value: 100.0
collision_value: -100.0
linear_weight: 0.5
angular_weight: 0.5
obstacle_weight: 0.5
obstacle_distance: 1.0
velocity_source: action
