# @package _global_
# DDPG on the frozen autoencoder's 480-dim embeddings (sections 3.3.2, 4.2): MLPs of
# 400 -> 300, the replay stores 480 floats. Needs a pretrained encoder:
#   python scripts/train.py +experiment=paper_ddpg_encoded obs.checkpoint=/abs/path/best.pt
# MLP updates are cheap, so this budget is larger than the pixel presets'.
defaults:
  - override /algo: ddpg_modified
  - override /obs: encoded
  - override /reward: lane
  - override /env: lane_following

env:
  kwargs:
    map: large_loop
    action_mode: wheels
    wheel_low: 0.0              # the paper's torques: forward-only wheels in [0, 1]
    wheel_high: 1.0
replay:
  capacity: 100000
train:
  total_steps: 10000
  start_steps: 1000
eval:
  every: 1000
  episodes: 5
checkpoint:
  every: 5000
