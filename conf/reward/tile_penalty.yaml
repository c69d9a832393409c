# The paper's equations 6 and 7: the lane reward plus delta * T, with
# T = R on a new tile and -N otherwise (section 3.5: alpha, delta, beta, gamma,
# R = 1, 0.2, -10, 40, 500; beta is written positive here, see rewards/lane.py).
# mode: every_step (T each step, N = steps already spent on the tile) or
# on_entry (T only when a tile is entered, N = earlier entries). Details in
# rewards/tile_penalty.py.
_target_: rewards.tile_penalty.tile_penalty_reward
alpha: 1.0
beta: 10.0
gamma: 40.0
delta: 0.2
R: 500.0
mode: every_step
off_road_value: -1000.0
collision_value: -1000.0
