# @package _global_
# The learning recipe from raw 120 x 160 camera frames: the paper's CNN, one shared encoder
# trained by the critic (the actor reads detached features), bf16 autocast (where the CPU
# or GPU runs bf16 natively) and channels_last. On the AMX CPU the reports ran on a CNN update
# cost about 0.1 s; on an AVX2 CPU (no native bf16, fp32) 0.8-1.2 s: one update per two env steps.
#   python scripts/train.py +recipe=pixels seed=0
defaults:
  - state
  - override /obs: pixels
  - _self_

algo:
  shared_encoder: true
  bf16: auto            # bf16 autocast where the CPU or GPU runs it natively (AMX, AVX512-BF16)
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
