# @package _global_
# Seed 000: TD3 reaching goals in a cluttered arena from a 20-sector laser, four
# robots feeding one replay, exploration noise 1.0 -> 0.1, a goal-distance curriculum.
#   python scripts/train.py +experiment=nav_td3
#   python scripts/evaluate.py run=RUN_DIR episodes=50
defaults:
  - override /env: goal_navigation
  - override /reward: goal
  - override /algo: td3
  - override /logger: none

algo:
  exploration_noise: 1.0         # seed 000: expl_noise 1 decaying to 0.1 (train.exploration)
  actor_lr: 1.0e-3               # seed 000's Adam defaults
  critic_lr: 1.0e-3
  batch_size: 128
  vector_hidden: [400, 300]      # seed 000 publishes [800, 600]

replay:
  capacity: 200000

train:
  total_steps: 60000             # all robots' steps together (about 20 min here)
  start_steps: 2000
  num_envs: 4                    # robots feeding the one replay (spawned workers)
  progress: false
  exploration:
    final: 0.1
    decay_steps: 30000
  curriculum:                    # the upper goal distance grows from env.kwargs.curriculum_start
    method: set_curriculum_progress
    steps: 30000
    every: 500

eval:
  every: 10000
  episodes: 20                   # the learning curve
  final_episodes: 50             # the final table (results.json)
  seed: 1000000                  # scenario k resets with seed 1,000,000 + k, whatever the run's seed
  video: false
