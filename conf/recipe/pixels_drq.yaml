# @package _global_
# The raw-CNN recipe plus the two levers that made it drive here: DrQ random shifts of
# every frame in every update (the critic cannot overfit single pixels) and 3-step returns
# (n-step was the one lever that sped up the state control, docs/results/learning). One
# seed lapped in all 5 evaluation episodes at 20,000 steps, where the plain pixel recipe
# had 40 % at 15,000 and never recovered from a resume without its replay. Its budget is the
# one the reports trained it for (35,000 steps; best.pt came at 30,000-35,000 in the main
# report's three seeds), not the plain pixel recipe's 15,000, which stops it before it laps.
#   python scripts/train.py +recipe=pixels_drq seed=0
defaults:
  - pixels
  - _self_

algo:
  augment_shift: 4      # pixels per axis (DrQ-v2: 4 at 84 x 84)
replay:
  n_step: 3
train:
  total_steps: 35000
