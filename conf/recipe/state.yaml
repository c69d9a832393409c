# @package _global_
# The learning recipe on the privileged state observation (lane pose, curvature ahead, v, omega,
# previous action): TD3, large_loop, reward=driving, the speed floor's wheels in [0.25, 0.75].
# It is the default run (conf/train.yaml, the schema's and the env's defaults), named here so the
# other recipes build on it and `+experiment=... +recipe=state` reads as it says.
#   duckdrive train seed=0      (the same as `duckdrive train +recipe=state seed=0`)
defaults:
  - override /algo: td3
  - override /obs: state
  - override /reward: driving
  - override /env: lane_following
