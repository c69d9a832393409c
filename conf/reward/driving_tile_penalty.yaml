# The paper's tile penalty on the recipe's reward, rewards.tile_penalty.driving_tile_penalty_reward.
# Keys are here for command-line overrides; values are the builder's defaults (tests/test_defaults.py).
_target_: rewards.tile_penalty.driving_tile_penalty_reward
alpha: 1.0
beta: 3.0
gamma: 40.0
delta: 0.2
R: 500.0
mode: every_step
off_road_value: -10.0
collision_value: -10.0
terminal: add
