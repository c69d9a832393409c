# gymnasium's Pendulum-v1: the check that the algorithms learn at all.
defaults:
  # Networks follow the observation space; this keeps the logged config honest.
  - override /obs@_global_.obs: vector
  - override /reward@_global_.reward: null   # Pendulum computes its own reward

id: Pendulum-v1
kwargs: {}
max_episode_steps: 200
