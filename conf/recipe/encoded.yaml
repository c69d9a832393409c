# @package _global_
# The learning recipe on the frozen autoencoder's 480-dim embeddings.
#   python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt seed=0
# Evaluations during training are fewer than the state recipe's (each step renders and
# encodes); the final numbers come from scripts/results_report.py on best.pt.
defaults:
  - state
  - override /obs: encoded
  - _self_

# 3-step returns and a lane-distance weight of 15 (the state recipe's is 3): with them the
# encoded agents drove under 2 cm of mean |lateral| in 3 of 3 seeds and lapped in 20 of 20
# episodes each (docs/results/learning).
replay:
  n_step: 3
reward:
  beta: 15.0

eval:
  episodes: 5
  final_episodes: 0

train:
  total_steps: 15000     # this CPU's equal budget for the encoded rows (about 13 min each here)
