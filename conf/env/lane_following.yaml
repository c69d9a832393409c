# duckdrive/LaneFollowing-v0: camera images of a Duckietown-style lane world.
# Every env kwarg is at the env's own default (driving/envs/lane_following.py and its parameter
# dataclasses: lane_following_defaults is built from them in driving/training/schema.py); see
# them with `duckdrive train --cfg job --package env`, override any, e.g. env.kwargs.map=town.
# This file holds only what the env's code does not: the evaluation's episode length and the
# held-out appearance set.
defaults:
  - lane_following_defaults
  - _self_

# Episodes of the evaluation (train.yaml's eval.max_episode_steps reads it): 1000 steps, 33 s,
# room for a lap of large_loop (14.2 m) from any start at the speed floor's 0.9 m/s.
eval_max_episode_steps: 1000

# Actuation randomisation for training (ActuationParams' *_range fields): each reset draws a
# robot up to 0.13 s late, with gain 0.85-1.15 and trim -0.07..0.07, so the suite's actuation
# conditions (delay 0.1 s, trim +-0.05, gain +-10 %) lie inside the training draws. Train with
# 'env.kwargs.actuation=${env.randomize_actuation}' (the env ignores this node).
randomize_actuation:
  delay_s_range: [0.0, 0.13]
  gain_range: [0.85, 1.15]
  trim_range: [-0.07, 0.07]

# The held-out appearance set: ranges outside the training ones (RandomizeParams), for evaluation only
# (the env ignores this node; it is not under kwargs). Evaluate on it with
#   python scripts/evaluate.py ... 'env.kwargs.randomize=${env.held_out_randomize}'
held_out_randomize:
  enabled: true
  light_azimuth_deg: [0.0, 360.0]
  light_elevation_deg: [15.0, 35.0]     # lower sun than any training draw
  light_intensity: [0.5, 0.75]          # darker
  light_colour: [0.75, 0.9]             # stronger colour cast
  ground_tint: [0.65, 0.85]
  ground_colour_jitter: [-40.0, 40.0]   # wider (contains the training range: colour draws overlap)
  texture_noise_std: [8.0, 14.0]
  texture_noise_cells_per_tile: 8
  object_colour: [0.4, 0.7]
  camera_height: [0.01, 0.02]
  camera_tilt_deg: [3.0, 6.0]
  camera_fov_deg: [4.0, 8.0]
  camera_forward: [0.01, 0.02]
  camera_lateral: [0.01, 0.02]
  exposure: [1.25, 1.5]
  blur_sigma: [0.8, 1.5]
  noise_std: [5.0, 10.0]
  distractors: 6
  distractor_clearance: 0.15
