# python scripts/results_report.py --config-name results_pixel_levers runs_root=RUNS
# The levers tried on the DrQ raw-CNN recipe after docs/results/learning was written, each at
# that report's protocol and pixel budget (35,000 steps, 3 seeds), so its rows compare with
# the DrQ row there. RUNS: the folder holding the run folders named below; a run folder that is
# gone is read from the archive beside the report (docs/results/pixel_levers/data).
runs_root: ???
out: docs/results/pixel_levers
title: "The DrQ raw-CNN recipe: levers after the main report"
notes: |
  Everything here ran on this machine: 2 shared CPU cores, no GPU, torch 2.13.0+cpu, one torch
  thread per training, three trainings at a time (load average 3-4). RUNS stands for the folder
  the runs were written to. The baseline is the DrQ row of docs/results/learning
  (`+recipe=pixels_drq`: DrQ random shifts, 3-step returns, the lane reward with beta 3): laps
  in 20 of 20 seeded episodes in 3 of 3 seeds at 35,000 steps, but turned back in 40 % of its
  episodes (all 8 clockwise starts of the 20, every seed: it learned to lap one way round),
  net lane metres 28.1-28.3 per 1000-step episode. Among the encoded agents, a heavier
  lane-distance weight (beta 15 instead of 3, with the same 3-step returns) removed the U-turns
  (turned back in 1 of 60 episodes); the first row here asks whether it does so from pixels.

  How each row was made (seeds s = 0, 1, 2; `hydra.run.dir=RUNS/<row>_s<s>`):

  ```bash
  python scripts/train.py +recipe=pixels_drq reward.beta=15 train.total_steps=35000 seed=$s   # pixels_drq_b15_s$s
  ```
refresh_missing_metrics: false
num_threads: 1       # torch threads (one: see driving/commands/__init__.py); null: every core
protocol:  # the protocol of docs/results/learning (conf/results.yaml)
  episodes: 20
  seed: 1000000
  max_episode_steps: 1000
rows:
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 15)": [pixels_drq_b15_s0, pixels_drq_b15_s1, pixels_drq_b15_s2]
generalisation:
  maps: [zigzag, loop, town]
  episodes: 5
  rows: ["Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 15)"]
gifs: true
conclusions: ""
hydra:
  run:
    dir: outputs/results/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
