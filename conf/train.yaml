# python scripts/train.py algo=td3 obs=pixels reward=lane
# Each run writes into its Hydra run folder (see driving/training/workspace.py).
# Every field is typed and documented in driving/training/schema.py; this file
# sets only what differs from the schema's defaults.
# env comes after the groups an env config may override (Hydra reads a defaults
# list from the end: an `override` in env/*.yaml reaches only groups listed before env).
defaults:
  - train_schema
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

# replay.capacity comes with the algo (10,000 baseline, 100,000 modified).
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
