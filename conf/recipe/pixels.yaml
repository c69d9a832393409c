# @package _global_
# The learning recipe from raw 120 x 160 camera frames: the paper's CNN, one shared encoder
# trained by the critic (the actor reads detached features), bf16 autocast and
# channels_last on this CPU, where a CNN update costs about 0.1 s: one update per two
# env steps.
#   python scripts/train.py +recipe=pixels seed=0
defaults:
  - state
  - override /obs: pixels
  - _self_

algo:
  shared_encoder: true
  bf16: true
  channels_last: true
  dropout: 0.0
replay:
  capacity: 50000
train:
  total_steps: 15000     # the encoded rows' budget
  updates_per_step: 0.5
eval:
  episodes: 5
  final_episodes: 0
