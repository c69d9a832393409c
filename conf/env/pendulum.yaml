# gymnasium's Pendulum-v1: the check that the algorithms learn at all.
defaults:
  - override /obs: vector

id: Pendulum-v1
kwargs: {}
max_episode_steps: 200
