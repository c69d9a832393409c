# duckdrive collect collect.out_dir=DATA/frames      (the preset behind the encoded result)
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
  # Frames in all: the 20,000 behind the encoded result (the paper: 50,000; the embeddings'
  # probe R^2 and the downstream laps held with 20,000 at 40 % of the pretraining minutes).
  total_frames: 20000
  # Frames per shard; the last shard may be shorter.
  shard_size: 2500
  # This fraction of the shards (spread evenly) is the validation split.
  val_fraction: 0.2
  # Teleport to a random drivable pose every this many steps (the paper: 10).
  teleport_every: 10
  # Maps to mix; each teleport picks one at random.
  maps: [large_loop]
  # Fraction of teleport segments driven by the scripted lane-following controller
  # instead of random actions (0: the paper's purely random actions). 0.3: the frames behind
  # the encoded result, so the encoder sees the road as a driving agent does.
  controller_fraction: 0.3
  controller:
    _target_: driving.experts.LaneFollowingController
    speed: 0.5
  # Reset the env before every teleport: with env.kwargs.randomize.enabled=true each
  # segment gets its own appearance (otherwise one per shard and per termination).
  reset_every_segment: false
  # Render every frame's pose a second time in the plain look (no randomisation, no movers,
  # the nominal camera) into the shards' `canonical` array: the targets of an autoencoder that
  # maps any look to one (pretrain.target=canonical). About twice the rendering.
  canonical: false
  progress: true

# Teleports draw poses this far from the lane centre and lane heading (env.sample_pose):
# a little wider than the training env's start distribution, so the frames cover more.
env:
  kwargs:
    # Random actions over the full wheel range (more varied poses than the speed floor's
    # [0.25, 0.75]): the frames behind the encoded result were collected so.
    wheel_low: 0.0
    wheel_high: 1.0
    start_lateral: 0.08
    start_angle_deg: 30.0

hydra:
  run:
    dir: outputs/collect/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
