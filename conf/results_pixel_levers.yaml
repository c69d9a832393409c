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
  thread per training, three trainings at a time (load average 3.0-3.4; about 90 minutes per run). RUNS stands for the folder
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
conclusions: |
  ## What the runs say (written for the runs above)

  **Beta 15 from pixels: no.** The lever that took the U-turns out of the encoded agents makes
  the DrQ raw CNN circle. At 35,000 steps (best.pt at 25,000, 30,000 and 35,000 steps) no
  seed laps large_loop in any of the 20 seeded episodes, and none leaves the road: each drives
  a few tiles (8.7-10 of the map's tiles on average) and then circles near the lane centre
  (|lateral| 2.9-3.2 cm) until the 1000 steps are up, seed 0 in tight circles (|omega| 3.55
  rad/s), seeds 1 and 2 in wider ones (1.71 and 2.12 rad/s; the DrQ recipe with beta 3 drives
  at 0.56). Every episode of every seed is "turned back": lane metres 19.6 / 24.9 / 24.0 per
  episode, net lane metres 8.0 / 4.4 / 3.9 (the DrQ row with beta 3: 28.1-28.3 net, laps in
  20 of 20).

  **The reward does not stop it.** Across the training-time evaluations the return rises to
  the end (about -30 at 5,000 steps, 235 at 35,000) and so do the lane metres (1 to 22),
  while the net lane metres peak at 15,000 steps (7.0) and fall to 3.4 (curves.png, right).
  The v.d term and the progress term measure speed and progress along the lane the robot
  faces (the lane pose follows the heading, as in the paper and gym-duckietown), so each half
  of a circle counts as driving along one of the two lanes: a circle costs only its lateral
  error. It is a local optimum, not the reward's best: the agents' return is 163 per
  1000-step episode against the PD expert's 548 under the same reward (the expert rows drive
  the first row's env under its reward). Our reading, not measured: a heavy lateral weight makes the curves, where a young policy's
  lateral error is largest, cost more than circling near a lane centre, and the agents settled
  there and did not leave it in 35,000 steps. The
  same agents, unchanged, drive on other maps: on loop all 3 seeds lap in 5 of 5
  episodes (net 27.9 / 15.6 / 26.9 m; seed 1 still turns back), on town they lap in 80 / 40 /
  80 % of the episodes, on zigzag they circle (0 %). On town the PD expert also reads 20 %
  turned back: one of its 5 episodes has 0.1 m fewer net than lane metres, where the two
  lookups choose different lanes at an intersection, so on maps with intersections the
  column also counts a few episodes that did not turn.

  So the DrQ recipe keeps beta 3. The lever these runs point to is a reward that measures
  progress in the direction of travel the episode started in (as the net lane metres do),
  which pays nothing for a circle and costs for a U-turn: built since (`reward.progress_direction=start`
  with `reward.alpha=0 reward.progress_weight=30`, tested on scripted circles). A first look,
  not a row of this report (training-time evaluations of 5 episodes, the last read at 25,000
  steps; the run was still going when the session ended, which ends it and loses its
  folder with the machine):

  ```bash
  python scripts/train.py +recipe=pixels_drq reward.beta=15 reward.alpha=0 reward.progress_weight=30 \
      reward.progress_direction=start train.total_steps=35000 seed=0   # pixels_drq_b15dir_s0
  ```

  seed 0 lapped in 5 of 5 episodes at 15,000, 20,000 and 25,000 steps (28.7, 28.8 and 28.0
  lane metres, the same net: no circle, no U-turn; |lateral| 1.5-2.0 cm, |omega| 0.64-0.74
  rad/s), where the three beta-15 runs above circled from 10,000-15,000 steps on; at 5,000
  and 10,000 steps it left the road. Seed 1 (the same command, seed=1) still left the road
  0.6-0.7 m in at 5,000, 10,000 and 15,000 steps. One seed in two, so far. Not run: the
  frame-stack lever (`obs.frame_stack=3`; one seed reached 30,000 steps without a lap in the
  last session, its run folder was lost with the machine) and the other seeds of it.
hydra:
  run:
    dir: outputs/results/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
