# python scripts/collect_frames.py collect.out_dir=DATA/frames
# Camera frames for pretraining the autoencoder (seed 003, section 3.3.2): random
# actions for total_frames steps, a teleport to a random drivable pose every
# teleport_every steps, frames written in uint8 shards split train/val by shard.
defaults:
  - env: lane_following
  - obs: pixels
  - _self_

seed: 0

collect:
  # Where the shards go (outside the repository: data is never committed). Required.
  out_dir: ???
  # Frames in all (the paper: 50,000 = 40,000 train + 10,000 validation).
  total_frames: 50000
  # Frames per shard; the last shard may be shorter.
  shard_size: 2500
  # This fraction of the shards (spread evenly) is the validation split.
  val_fraction: 0.2
  # Teleport to a random drivable pose every this many steps (the paper: 10).
  teleport_every: 10
  # Maps to mix; each teleport picks one at random.
  maps: [large_loop]
  # Fraction of teleport segments driven by the scripted lane-following controller
  # instead of random actions (0: the paper's purely random actions).
  controller_fraction: 0.0
  controller:
    _target_: driving.experts.LaneFollowingController
    speed: 0.5
  # Reset the env before every teleport: with env.kwargs.randomize.enabled=true each
  # segment gets its own appearance (otherwise one per shard and per termination).
  reset_every_segment: false
  progress: true

# Teleports draw poses this far from the lane centre and lane heading (env.sample_pose):
# a little wider than the training env's start distribution, so the frames cover more.
env:
  kwargs:
    start_lateral: 0.08
    start_angle_deg: 30.0

hydra:
  run:
    dir: outputs/collect/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
