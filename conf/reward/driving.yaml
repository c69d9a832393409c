# The recipe's reward, rewards.progress.driving_reward (its docstring: the terms and why).
# Each key is here so the command line can override it (reward.beta=5); the values are the
# builder's defaults, and tests/test_defaults.py fails when the two disagree.
_target_: rewards.progress.driving_reward
alpha: 1.0
beta: 3.0
gamma: 40.0
progress_weight: 0.0
omega_weight: 0.0
off_road_value: -10.0
collision_value: -10.0
terminal: add
progress_direction: heading
