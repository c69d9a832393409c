# python scripts/train.py algo=td3 obs=pixels reward=lane
# Each run writes into its Hydra run folder (see driving/workspace.py).
# env comes after the groups an env config may override (Hydra reads a defaults
# list from the end: an `override` in env/*.yaml reaches only groups listed before env).
defaults:
  - algo: td3
  - obs: pixels
  - reward: lane
  - env: lane_following
  - logger: offline
  # --multirun fans out through joblib by default (parallel local jobs, one
  # torch thread each); hydra/launcher=submitit_slurm|submitit_local|ray for clusters.
  - override hydra/launcher: joblib
  - _self_

seed: 0
# cpu or cuda[:N]; the agent's networks and updates run there.
device: cpu

train:
  # Environment steps in all.
  total_steps: 100000
  # Uniform random actions (and no updates) for the first steps.
  start_steps: 1000
  # Gradient updates per environment step once training starts.
  updates_per_step: 1
  # torch.set_num_threads for this job; null: all cores.
  num_threads: null
  # Continue the run in this folder from checkpoints/latest.pt.
  resume: false
  # A tqdm bar with steps/s and the last evaluation return.
  progress: true

eval:
  # Evaluate every this many environment steps (and at the end).
  every: 5000
  # Episodes per evaluation, without exploration noise (the paper uses 5).
  episodes: 5
  # An mp4 of the first episode of each evaluation, in videos/.
  video: true
  video_fps: 30
  video_max_frames: 1000

checkpoint:
  # Write checkpoints/latest.pt every this many environment steps (and at the end).
  every: 10000

# replay.capacity comes with the algo (10,000 baseline, 100,000 modified).
replay:
  # Also write checkpoints/replay.pt (large: about 5.8 GB at 100,000 frames of 120 x 160).
  save: false

hydra:
  run:
    dir: outputs/train/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    # Job folders are numbered (paths stay usable as command-line values); each
    # job's .hydra/overrides.yaml says what it changed, which compare_runs reads.
    subdir: ${hydra.job.num}
  job:
    chdir: false
  # The joblib launcher runs n_jobs=-1 (one job per core) by default; each job is
  # its own process, so torch threads, RNGs and pybullet clients never leak
  # between jobs. Set hydra.launcher.n_jobs=N to change it.
