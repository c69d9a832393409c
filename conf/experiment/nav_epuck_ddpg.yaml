# @package _global_
# Seed 001: DDPG driving an e-puck-like robot to a target in a fixed arena from 8
# proximity sensors, several robots feeding one replay ("several robots to one supervisor").
#   python scripts/train_nav.py +experiment=nav_epuck_ddpg
#   python scripts/evaluate_nav.py +experiment=nav_epuck_ddpg +weights=RUN/checkpoints/latest.pt
defaults:
  - override /env: goal_navigation_epuck
  - override /reward: epuck
  - override /algo: ddpg
  - override /logger: none

seed: 0

algo:
  exploration_noise: 0.1         # the seed's Gaussian action noise
  batch_size: 128

replay:
  capacity: 200000

train:
  total_steps: 60000
  start_steps: 2000
  updates_per_step: 1
  num_threads: 1
  progress: false

eval:
  every: 10000
  episodes: 5
  video: false

nav:
  num_envs: 4
  asynchronous: true
  hidden: [400, 300]
  noise_start: 0.1               # constant
  noise_end: 0.1
  noise_decay_steps: 0
  curriculum_steps: 0
  eval_every: 20000
  eval_scenarios: 10
  final_scenarios: 50
  scenario_seed: 1000000
  video_episodes: 2
