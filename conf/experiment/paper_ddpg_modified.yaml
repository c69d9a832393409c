# @package _global_
# The paper's modified DDPG (section 3.3.1): wheel torques in [0, 1], an extra fully
# connected layer on the action in the critic, a 100,000-frame replay, lower dropout.
# Budget as ddpg_baseline (paper: 300,000 steps).
defaults:
  - override /algo: ddpg_modified
  - override /obs: pixels
  - override /reward: lane
  - override /env: lane_following

env:
  kwargs:
    map: large_loop
    action_mode: wheels
    wheel_low: 0.0
    wheel_high: 1.0
algo:
  modified_critic: true
  dropout: 0.1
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
