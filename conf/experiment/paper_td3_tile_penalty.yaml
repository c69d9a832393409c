# @package _global_
# TD3 (modified architecture) with the tile-penalty reward of section 3.5
# (equations 6-7; alpha, delta, beta, gamma, R = 1, 0.2, 10 on |l|, 40, 500).
# Budget as ddpg_baseline (paper: 300,000 steps).
defaults:
  - override /algo: td3_modified
  - override /obs: pixels
  - override /reward: tile_penalty
  - override /env: lane_following

env:
  kwargs:
    map: large_loop
    action_mode: wheels
    wheel_low: 0.0              # the paper's torques: forward-only wheels in [0, 1]
    wheel_high: 1.0
algo:
  shared_encoder: true
  bf16: auto            # bf16 autocast where the CPU or GPU runs it natively (AMX, AVX512-BF16)
  channels_last: true
replay:
  capacity: 100000
train:
  total_steps: 3000
  start_steps: 1000
eval:
  every: 1000
  episodes: 5
checkpoint:
  every: 2000
