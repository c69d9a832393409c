# Seed 000 (TD3 navigation), as its video states it: +100 at the goal, -100 on
# a collision, otherwise v - |omega|. goal_published.yaml is the variant of the
# code it came from.
_target_: rewards.goal.goal_reward
goal_value: 100.0
collision_value: -100.0
linear_weight: 1.0
angular_weight: 1.0
obstacle_weight: 0.0
obstacle_distance: 1.0
velocity_source: measured   # measured (v, omega) or action (action[0], action[1])
