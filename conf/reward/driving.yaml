# The learning recipe's reward (issue 11): equation 1's terms with a moderate terminal
# *penalty added* to the step's reward, instead of -1000 replacing it.
#   r = alpha * v.d - beta * |l| + gamma * C - omega_weight * |omega| + progress_weight * progress
#       + (off_road_value | collision_value on the step the episode terminates)
# Why: -1000 is about 8x the best discounted return of driving (1.2 / (1 - 0.99) = 120), so
# the critic ranks standing still above any policy that drives and then fails.
_target_: rewards.progress.progress_reward
alpha: 1.0
beta: 3.0
gamma: 40.0
progress_weight: 0.0
omega_weight: 0.0
off_road_value: -10.0
collision_value: -10.0
terminal: add
# heading: progress along the lane the robot faces (as v.d: each half of a circle counts);
# start: along the episode's first direction of travel (a circle earns nothing, a U-turn costs).
# With alpha=0 and progress_weight=30 nothing pays for circles; on DrQ pixels (3 seeds,
# docs/results/pixel_levers) one seed in three lapped, the others learned to leave the road:
# with beta 15 a step at more than about 5 cm of lateral error then costs more than it earns.
progress_direction: heading
