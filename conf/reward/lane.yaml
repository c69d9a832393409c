# The paper's equation 1 (gym-duckietown's default reward):
#   r = alpha * v.d - beta * |l| + gamma * C,  C <= 0
# Weights are non-negative importances; the paper's "beta = -10" is beta: 10
# here (sign convention: rewards/lane.py). Terminal values replace the dense
# reward on the step they fire.
_target_: rewards.lane.lane_reward
alpha: 1.0
beta: 10.0
gamma: 40.0
off_road_value: -1000.0
collision_value: -1000.0
