# @package _global_
# The raw-CNN recipe plus the two levers that made it drive here: DrQ random shifts of
# every frame in every update (the critic cannot overfit single pixels) and 3-step returns
# (n-step was the one lever that sped up the state control, docs/results/learning). One
# seed lapped in all 5 evaluation episodes at 20,000 steps, where the plain pixel recipe
# had 40 % at 15,000 and never recovered from a resume without its replay.
#   python scripts/train.py +recipe=pixels_drq seed=0
defaults:
  - pixels
  - _self_

algo:
  augment_shift: 4      # pixels per axis (DrQ-v2: 4 at 84 x 84)
replay:
  n_step: 3
