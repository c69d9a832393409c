# @package _global_
# The learning recipe on the privileged state observation (lane pose, curvature ahead,
# v, omega, previous action): the control that separates RL from perception.
#   python scripts/train.py +recipe=state seed=0
# Everything not set here is the default (conf/train.yaml, driving/training/schema.py).
defaults:
  - override /algo: td3
  - override /obs: state
  - override /reward: driving
  - override /env: lane_following

env:
  kwargs:
    map: large_loop
    action_mode: wheels
    # A speed floor: with wheels in [0, 1] behind a tanh, "stop" is the saturated corner and
    # one wheel at 1 with the other at 0 turns 3.4x faster than the tightest curve needs.
    wheel_low: 0.25
    wheel_high: 0.75
replay:
  capacity: 100000
  # Saved with every checkpoint, so that train.resume=true continues the run it stopped: a
  # raw-CNN run resumed at 15,000 steps with an empty replay fell from 40 % laps to none and
  # stayed there to 35,000 (docs/results/learning). Small here (the filled part only: about
  # 0.6 GB at 10,000 pixel frames, 19 MB at 10,000 embeddings).
  save: true
train:
  total_steps: 30000
  start_steps: 1000
  num_threads: 1
  progress: false
eval:
  every: 5000
  episodes: 10
  final_episodes: 20
  seed: 1000000          # every seed and every row meets the same start poses
  max_episode_steps: 1000  # 33 s: room for a lap of large_loop (about 14.2 m) from any start
  video: false
checkpoint:
  every: 5000
