# python scripts/results_report.py runs_root=RUNS out=docs/results/learning
# RUNS: the folder holding the run folders named below (each trained by the command in
# docs/results/learning/README.md); a row whose runs are missing is left out, with a warning.
runs_root: ???
out: docs/results/learning
title: "Agents that drive: the recipe, the paper's settings, and the comparison"
notes: |
  Everything here ran on this machine: 2 shared CPU cores, no GPU, torch 2.13.0+cpu, one torch
  thread per training, two trainings at a time (load average 3-8 throughout). RUNS and AE_RUN
  stand for the folders the runs were written to.

  How each row was made (seeds s = 0, 1, 2; `hydra.run.dir=RUNS/<row>_s<s> logger=none`):

  ```bash
  # the autoencoder: 20,000 frames of large_loop (30 % of the segments driven by the PD expert), 3 epochs
  python scripts/collect_frames.py collect.out_dir=DATA/frames_ll20k collect.total_frames=20000 collect.controller_fraction=0.3
  python scripts/pretrain_autoencoder.py pretrain.data_dir=DATA/frames_ll20k pretrain.epochs=3 pretrain.lr=1e-3 \
      pretrain.bf16=true pretrain.channels_last=true pretrain.num_threads=1 hydra.run.dir=AE_RUN
  python scripts/train.py +recipe=state seed=$s                                          # state_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt seed=$s  # encoded_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt reward=driving_tile_penalty seed=$s  # encoded_tile_s$s
  python scripts/train.py +experiment=paper_ddpg_encoded algo=td3_modified obs.checkpoint=AE_RUN/checkpoints/best.pt \
      train.total_steps=15000 eval.every=5000 eval.seed=1000000 checkpoint.every=5000 eval.video=false seed=$s  # paper_encoded_s$s
  python scripts/train.py +recipe=pixels seed=$s                                         # pixels_s$s
  python scripts/train.py +recipe=pixels reward=driving_tile_penalty seed=$s             # pixels_tile_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt env.kwargs.wheel_low=0.0 env.kwargs.wheel_high=1.0 seed=0  # encoded_free_speed_s0
  python scripts/results_report.py runs_root=RUNS out=docs/results/learning               # this page
  ```

  The recipe (`conf/recipe/`): TD3 (twin critics, policy noise 0.2, delay 2), Adam 1e-4 / 1e-3,
  batch 64, Gaussian exploration 0.1, 1,000 random warm-up steps; the `driving` reward
  (alpha 1 on v.d, beta 3 on |l|, gamma 40 on the proximity penalty, a -10 terminal penalty
  *added* to the step instead of -1000 *replacing* it); wheel commands in [0.25, 0.75] (a
  speed floor); evaluation on fixed seeded starts every 5,000 steps; best.pt kept by clean lane
  metres (lane metres of episodes that did not terminate). Pixels: the paper's CNN shared by
  actor and critic (the critic trains it), bf16 autocast, channels_last, one update per two env
  steps. The paper's settings: -1000 terminal values that replace the step's reward, wheels in
  [0, 1], beta 10, the modified critic. Budgets: 30,000 env steps for the state control,
  15,000 for every encoded and pixel row (the paper trained 300,000).
protocol:
  episodes: 20
  seed: 1000000
  max_episode_steps: 1000
rows:
  "State TD3 (recipe, control)": [state_s0, state_s1, state_s2]
  "Encoded TD3 (recipe), lane reward": [encoded_s0, encoded_s1, encoded_s2]
  "Encoded TD3 (recipe), tile penalty": [encoded_tile_s0, encoded_tile_s1, encoded_tile_s2]
  "Encoded TD3 (paper settings), lane reward": [paper_encoded_s0, paper_encoded_s1, paper_encoded_s2]
  "Raw CNN TD3 (recipe), lane reward": [pixels_s0, pixels_s1, pixels_s2]
  "Raw CNN TD3 (recipe), tile penalty": [pixels_tile_s0, pixels_tile_s1, pixels_tile_s2]
  "Encoded TD3 (recipe, no speed floor: wheels in [0, 1])": [encoded_free_speed_s0]
generalisation:
  maps: [zigzag, loop, town]
  episodes: 5
  rows: ["State TD3 (recipe, control)", "Encoded TD3 (recipe), lane reward", "Raw CNN TD3 (recipe), lane reward"]
gifs: true
hydra:
  run:
    dir: outputs/results/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
