# @package _global_
# Seed 001: DDPG driving an e-puck-like robot to a target in a fixed arena from 8
# proximity sensors, several robots feeding one replay ("several robots to one supervisor").
#   python scripts/train.py +experiment=nav_epuck_ddpg
#   python scripts/evaluate.py run=RUN_DIR episodes=50
defaults:
  - override /env: goal_navigation_epuck
  - override /reward: epuck
  - override /algo: ddpg
  - override /logger: none

algo:
  exploration_noise: 0.1         # the seed's Gaussian action noise, constant
  batch_size: 128
  vector_hidden: [400, 300]

replay:
  capacity: 200000

train:
  total_steps: 60000
  start_steps: 2000
  num_envs: 4
  progress: false

eval:
  every: 20000
  episodes: 10
  final_episodes: 50
  seed: 1000000
  video: false
