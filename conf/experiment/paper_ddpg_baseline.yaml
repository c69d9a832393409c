# @package _global_
# The paper's baseline (section 3.2, gym-duckietown's DDPG): velocity/steering
# actions, a 10,000-frame replay, dropout 0.5 between CNN and heads, the lane reward.
# Budget: the paper trained 300,000 steps (over 24 h on its hardware); this
# preset's default fits this 2-core CPU (about 10-15 min on a busy machine): train.total_steps=300000 for the paper's.
# CPU choice: one shared CNN with bf16 (where native) + channels_last (8x the paper-faithful
# update rate on the AMX CPU the reports ran on); algo.shared_encoder=false algo.bf16=false
# algo.channels_last=false is the paper-faithful network (about 1 update/s there).
defaults:
  - override /algo: ddpg
  - override /obs: pixels
  - override /reward: lane
  - override /env: lane_following

env:
  kwargs:
    map: large_loop
    action_mode: velocity_steering
algo:
  dropout: 0.5
  shared_encoder: true
  bf16: auto            # bf16 autocast where the CPU or GPU runs it natively (AMX, AVX512-BF16)
  channels_last: true
replay:
  capacity: 10000
train:
  total_steps: 3000
  start_steps: 1000
eval:
  every: 1000
  episodes: 5
checkpoint:
  every: 2000
