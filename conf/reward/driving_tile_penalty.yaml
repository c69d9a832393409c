# The tile penalty of the paper's equations 6-7 (delta * T: R for a new tile, -N for a
# revisit, delta 0.2, R 500) on the recipe's reward (terminal penalty added, beta 3),
# so the comparison with reward=driving isolates the tile term.
_target_: rewards.tile_penalty.tile_penalty_reward
alpha: 1.0
beta: 3.0
gamma: 40.0
delta: 0.2
R: 500.0
mode: every_step
off_road_value: -10.0
collision_value: -10.0
terminal: add
