# duckdrive train            (the state recipe: TD3 on the lane pose, large_loop, reward=driving)
# duckdrive train +recipe=encoded obs.checkpoint=AE/checkpoints/best.pt   (embeddings)
# duckdrive train +recipe=pixels_drq                                       (raw pixels, DrQ CNN)
# duckdrive train +experiment=paper_td3_modified                           (the paper's settings)
# Each run writes into its Hydra run folder (see driving/training/workspace.py).
# Every field is typed and documented in driving/training/schema.py; this file
# sets only what differs from the schema's defaults.
# env comes after the groups an env config may override (Hydra reads a defaults
# list from the end: an `override` in env/*.yaml reaches only groups listed before env).
defaults:
  - train_schema
  - algo: td3
  - obs: state
  - reward: driving
  - env: lane_following
  - logger: offline
  # --multirun fans out through joblib by default (parallel local jobs, one
  # torch thread each); hydra/launcher=submitit_slurm|submitit_local|ray for clusters.
  - override hydra/launcher: joblib
  - _self_

seed: 0
# cpu or cuda[:N]; the agent's networks and updates run there.
device: cpu

# The env config's evaluation episode length where it has one (lane: 1000 steps), else the env's.
eval:
  max_episode_steps: ${oc.select:env.eval_max_episode_steps,null}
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
