# @package _global_
# Seed 000: TD3 reaching goals in a cluttered arena from a 20-sector laser.
#   python scripts/train_nav.py +experiment=nav_td3          (vector envs, noise decay, curriculum)
#   python scripts/evaluate_nav.py +experiment=nav_td3 +weights=RUN/checkpoints/latest.pt
# scripts/train.py +experiment=nav_td3 trains the same env and agent with the workspace's
# one-env loop (constant exploration noise, the env's own curriculum, no scenario evaluation).
defaults:
  - override /env: goal_navigation
  - override /reward: goal
  - override /algo: td3
  - override /logger: none

seed: 0

env:
  kwargs:
    curriculum_steps: 0          # the run drives the curriculum: nav.curriculum_steps

algo:
  exploration_noise: 1.0         # nav.noise_start .. nav.noise_end in train_nav.py
  actor_lr: 1.0e-3               # seed 000's Adam defaults
  critic_lr: 1.0e-3
  batch_size: 128
  discount: 0.99

replay:
  capacity: 200000

train:
  total_steps: 60000             # all robots' steps together (about 20 min here)
  start_steps: 2000
  updates_per_step: 1
  num_threads: 1
  progress: false

eval:
  every: 10000
  episodes: 10
  video: false

nav:
  num_envs: 4                    # robots feeding the one replay
  asynchronous: true             # AsyncVectorEnv (spawned workers); false: SyncVectorEnv
  hidden: [400, 300]             # MLP widths; seed 000 publishes [800, 600]
  noise_start: 1.0               # seed 000: expl_noise 1 decaying to 0.1
  noise_end: 0.1
  noise_decay_steps: 30000
  curriculum_steps: 30000        # upper goal distance grows from env.kwargs.curriculum_start to goal_distance[1]
  eval_every: 10000
  eval_scenarios: 20             # the learning curve
  final_scenarios: 50            # the final table
  scenario_seed: 1000000         # scenario k resets with seed scenario_seed + k
  video_episodes: 3
