# @package _global_
# The learning recipe on the frozen autoencoder's 480-dim embeddings.
#   python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt seed=0
defaults:
  - state
  - override /obs: encoded
  - _self_
