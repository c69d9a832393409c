# python scripts/results_report.py --config-name results_pixel_levers runs_root=RUNS
# The levers tried on the DrQ raw-CNN recipe after docs/results/learning was written, each at
# that report's protocol and pixel budget (35,000 steps, 3 seeds), so its rows compare with
# the DrQ row there (the frame-stack, LayerNorm, pre-tanh penalty, 1-step and no-shift rows: on another CPU; see its notes). RUNS: the folder holding the run folders named below; a run folder that is
# gone is read from the archive beside the report (docs/results/pixel_levers/data).
runs_root: ???
out: docs/results/pixel_levers
title: "The DrQ raw-CNN recipe: levers after the main report"
notes: |
  Everything here but the frame-stack, LayerNorm, pre-tanh penalty, 1-step and no-shift rows (below) ran on the main report's machine (an Intel CPU with AMX): 2 shared CPU cores, no GPU, torch 2.13.0+cpu, one torch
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
  python scripts/train.py +recipe=pixels_drq reward.beta=15 reward.alpha=0 reward.progress_weight=30 \
      reward.progress_direction=start train.total_steps=35000 seed=$s                        # pixels_drq_b15dir_s$s
  python scripts/train.py +recipe=pixels_drq reward.alpha=0 reward.progress_weight=30 \
      reward.progress_direction=start train.total_steps=35000 seed=0                         # pixels_drq_b3dir_s0
  # later, on another machine (below): the last three frames stacked in the channels, in two sittings:
  # stopped after the 20,000-step checkpoint (its process killed once "checkpoint at step 20000:" was
  # logged), then continued to the full 35,000 with train.resume=true
  python scripts/train.py +recipe=pixels_drq obs.frame_stack=3 seed=$s                   # pixels_drq_fs3_s$s
  # LayerNorm + tanh on the CNN's flat features, the full 35,000 steps (seeds 0 and 1 in two
  # sittings: stopped after the 10,000-step checkpoint, then continued with train.resume=true)
  python scripts/train.py +recipe=pixels_drq algo.layer_norm=true seed=$s                # pixels_drq_ln_s$s
  # a penalty on the actor's pre-tanh output (weight 1.0), the full 35,000 steps (seeds 0 and 1 in
  # two sittings: their processes ended with a session, then continued with train.resume=true)
  python scripts/train.py +recipe=pixels_drq algo.preact_penalty=1.0 seed=$s             # pixels_drq_pre_s$s
  # the DrQ shifts without the 3-step returns (one of the recipe's two levers taken away), 35,000 steps
  python scripts/train.py +recipe=pixels_drq replay.n_step=1 seed=$s                     # pixels_drq_n1_s$s
  # the 3-step returns without the DrQ shifts (the recipe's other lever taken away), 35,000 steps in
  # two sittings: stopped after the 5,000-step checkpoint, then continued with train.resume=true
  python scripts/train.py +recipe=pixels_drq algo.augment_shift=0 seed=$s                # pixels_drq_noshift_s$s
  ```

  The directed-progress rows (`reward.progress_direction=start`: progress measured along the
  episode's first direction of travel, `reward.alpha=0`: no v.d term) were trained from a
  frozen tree at d7fb5d4. pixels_drq_b15dir_s0 and _s1 were stopped at their 25,000- and
  15,000-step checkpoints when a session ended and continued from them with
  `train.resume=true` (replay saved); their wall minutes add up the two training processes
  and leave out the pause. The beta-3 directed row has one seed: its seed 1 drove the same
  dead-straight line off the road at its 5,000-step evaluation as seed 0 did at 5,000-15,000,
  and was stopped at about 6,000 steps to give its core to the expert warm-up run (conclusions).

  The frame-stack row ran later on another machine, an AMD EPYC with AVX-512 and AVX512-BF16
  (no AMX; 2 shared cores, no GPU), so `algo.bf16=auto` turned bf16 autocast on (there a CNN
  forward and backward pass on a batch of 64 stacked frames took 0.35 s under bf16 against
  1.13 s in fp32), from a frozen tree at 86470c5 (best.pt kept by clean net lane metres), its
  three seeds at a time (load average about 3.1) to their 20,000-step checkpoints, where a
  session ended. Two sessions later the three were continued to 35,000 steps with
  `train.resume=true` (replay saved) on the same machine, beside three other trainings (the
  pre-tanh penalty's, started at nice 10 to leave the cores to these; load average about 6).
  Their wall minutes add up the two sittings (about 95 and 60 minutes).

  The LayerNorm row ran on the frame-stack row's machine and frozen tree, at the full 35,000
  steps. Seeds 0 and 1 ran two at a time to their 10,000-step checkpoints (about 21 minutes
  each), were stopped there at a session's end, and were continued to 35,000 with
  `train.resume=true` (replay saved) beside seed 2, started from nothing: the three at a time
  (load average about 3.1). Their wall minutes add up the two sittings.

  The pre-tanh-penalty row (`algo.preact_penalty=1.0`: the mean square of the actor's
  pre-tanh output added to its loss, to keep it off the tanh's flat corners) ran on the same
  machine and frozen tree, at the full 35,000 steps. Seeds 0 and 1 ran two at a time until a
  session ended (after their 25,000- and 15,000-step checkpoints; steps past those were lost
  with the processes) and were continued in the next with `train.resume=true` (replay saved),
  beside seed 2, started from nothing, and the frame-stack row's last 15,000 steps: these
  three at nice 10 (load average about 6 until the frame-stack runs ended, then 2-3). Their
  wall minutes add up the sittings, each to its process's last logged line.

  The 1-step row (`replay.n_step=1`: the recipe's DrQ shifts with 1-step returns, which asks
  whether the 3-step returns are needed; the plain pixel recipe of docs/results/learning has
  neither lever) ran on the same machine and frozen tree at the full 35,000 steps in one
  sitting, its three seeds at a time (load average about 3; from its 12th to its 53rd minute beside three
  more trainings at nice 10, which took about 7 % of a core each and were stopped).

  The no-shift row (`algo.augment_shift=0`: the recipe's 3-step returns without its DrQ
  shifts, the other half of the same question) ran on the same machine and frozen tree at the
  full 35,000 steps, its three seeds at a time (load average about 3) in two sittings: to
  their 5,000-step checkpoints (11-15 minutes), where a session ended, then continued with
  `train.resume=true` (replay saved) to 35,000 in the next (75-80 minutes). Their wall minutes
  add up the two sittings.
refresh_missing_metrics: false
num_threads: 1       # torch threads (one: see driving/commands/__init__.py); null: every core
protocol:  # the protocol of docs/results/learning (conf/results.yaml)
  episodes: 20
  seed: 1000000
  max_episode_steps: 1000
rows:
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 15)": [pixels_drq_b15_s0, pixels_drq_b15_s1, pixels_drq_b15_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 15, directed progress)": [pixels_drq_b15dir_s0, pixels_drq_b15dir_s1, pixels_drq_b15dir_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 3, directed progress)": [pixels_drq_b3dir_s0]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, frame stack 3)": [pixels_drq_fs3_s0, pixels_drq_fs3_s1, pixels_drq_fs3_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, LayerNorm + tanh on the CNN features)": [pixels_drq_ln_s0, pixels_drq_ln_s1,
                                                                                             pixels_drq_ln_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, pre-tanh penalty 1.0)": [pixels_drq_pre_s0, pixels_drq_pre_s1, pixels_drq_pre_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 1-step returns)": [pixels_drq_n1_s0, pixels_drq_n1_s1, pixels_drq_n1_s2]
  "Raw CNN TD3 (recipe, 3-step returns, no DrQ shifts)": [pixels_drq_noshift_s0, pixels_drq_noshift_s1,
                                                           pixels_drq_noshift_s2]
generalisation:
  maps: [zigzag, loop, town]
  episodes: 5
  rows: ["Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 15)",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 15, directed progress)",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 3, directed progress)",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, frame stack 3)",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, LayerNorm + tanh on the CNN features)",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, pre-tanh penalty 1.0)",
         "Raw CNN TD3 (recipe, DrQ shifts, 1-step returns)",
         "Raw CNN TD3 (recipe, 3-step returns, no DrQ shifts)"]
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
  which pays nothing for a circle and costs for a U-turn: `reward.progress_direction=start`
  with `reward.alpha=0 reward.progress_weight=30` (the next two rows).

  **Directed progress with beta 15: one seed in three, and it drives the best laps here.**
  Seed 0 laps in 20 of 20 seeded episodes (best.pt at 20,000 steps; every training-time
  evaluation from 15,000 to 35,000 steps lapped 5 of 5), 28.6 lane metres with the net
  equal: it drives the way it starts from the 8 clockwise starts too (turned back 0 %, where
  the DrQ recipe with beta 3 turns around in all 8), at 1.6 cm |lateral| and 0.69 rad/s.
  Seeds 1 and 2 never lap: their best.pt (5,000 and 10,000 steps) leaves the road after
  0.7 and 7.3 m. Why, from the reward terms of their evaluations: with no v.d term a step
  earns only its progress (30 x about 0.027 m = 0.73-0.86 per step) and costs 15 |l|, which is
  more than that above about 5 cm of lateral error (seed 1's episodes: -1.15 per step against
  +0.73, at 7.7 cm). Until a policy keeps within about 5 cm, every step it drives costs
  reward, and ending the episode (the recipe's -10) is the better deal: seed 2 drove 7.3 m
  in 265 steps at 10,000 steps (return -220) and then learned to leave the road within about
  a second (returns -8 to -22 from 15,000 to 35,000 steps); seed 1 did so from the start.
  Seed 0 made the same turn at 5,000-10,000 steps (0.8-0.9 m), but at 15,000 it was centred
  (1.5 cm: -0.24 per step against +0.86) and stayed. So the lever is right about circles and
  U-turns and wrong about its scale: a step reward that is negative for a young driver pays
  it to die. Its generalisation is weaker than the heading-reward rows': seed 0 laps loop
  in 5 of 5 episodes but leaves the road on town within 1.4 m (0 %) and on zigzag (0 %);
  seed 2's 10,000-step policy laps loop (100 %) and town in 60 %.

  **The expert warm-up does not get it out.** One first look, not a row: the same command
  as seed 1 with `train.warmup.policy=expert` (the PD expert with noise drives the 1,000
  warm-up steps; `# pixels_drq_b15dir_exp_s1`). At 5,000 steps it drove 5.8 m in 593 steps
  (return -382, 5.2 cm |lateral|), seed 1 without it 0.7 m; at 10,000 and 15,000 steps it
  left the road after 0.5 and 0.4 m (returns -17): the same lesson, a little later.
  At 20,000 steps it left after 0.15 m (11 steps, return -15); it was stopped there (about
  20,500 steps) to leave the cores to this report.

  **Directed progress with beta 3: the dead-straight line.** Every step pays now (30 x 0.027
  against 3 |l|), but seed 0 drives both wheels at one command (|omega| 0) from every start,
  0.87 m straight off the road in 32 steps (return 4.7), at every training-time evaluation
  from 5,000 to 35,000 steps: the same saturated corner two of the three DrQ tile-penalty
  seeds of docs/results/learning fell into (our reading, not measured: there the gradient
  through the actor's tanh vanishes, so nothing pulls it out). Its seed 1 drove the same line at 5,000 steps (stopped there, notes).
  Under the protocol (best.pt at 5,000 steps: every evaluation read the same, and the first
  is kept) it drives 0.86 m in every episode, and 0.7-1.5 m on zigzag, loop and town.

  **A larger progress weight: the straight line again.** A first look, not a row: the beta-15
  directed command with `reward.progress_weight=60` (a step then pays at the lateral errors
  seeds 1 and 2 drove at: 60 x 0.027 = 1.6 against 15 x 0.077 = 1.15), seeds 1 and 2
  (`# pixels_drq_b15dir_pw60_s$s`, from the same frozen tree, two at a time, stopped at about
  16,000 steps before the session's end). At 5,000, 10,000 and 15,000 steps both drive the beta-3 row's dead-straight
  line (|omega| 0: both wheels at one command, 0.87 m off the road in 32 steps, return -0.9):
  with a step that pays, the actor sits in a corner of its tanh instead of learning to die. Of the eight directed-progress
  runs started here (rows and first looks) one laps; the heading-reward DrQ recipe laps in
  3 of 3 seeds.

  So no directed-progress setting here is a recipe: the DrQ recipe keeps the heading reward
  with beta 3 (laps in 20 of 20 in 3 of 3 seeds, turning around in its 8 clockwise starts).
  Left to try: the heading term back at a small weight beside the directed progress, or
  something against the saturated corner (a penalty on the actor's pre-tanh output).

  **A frame stack of 3: two seeds of three lap at 35,000 steps, one of them late, and one
  never drives.** On another CPU (notes). Seeds 1 and 2 lap in 20 of 20 seeded episodes
  (best.pt at 25,000 and 30,000 steps: 28.6 and 27.9 lane metres, 28.2 and 27.5 net,
  |lateral| 2.5 and 7.4 cm, |omega| 0.56 and 0.60 rad/s) and turn back in 40 and 45 % of
  them (the recipe: 40 %, its 8 clockwise starts). Seed 0 never lapped in a training-time
  evaluation (5 episodes every 5,000 steps): at each of the seven it left the road within
  about 0.8 m, turning (|omega| 0.8-2.2 rad/s), so its best.pt is the first (5,000 steps)
  and leaves the road within 1.4 m in every episode. Its 35,000-step latest.pt under the
  report's protocol (`python scripts/evaluate.py run=RUNS/pixels_drq_fs3_s0
  checkpoint=latest.pt`) laps in 6 of 20 episodes (9.0 lane metres, |lateral| 6.7 cm,
  |omega| 1.06 rad/s, 14 end early, 1 in a collision); its 20,000-step latest.pt had lapped
  in 7 of 20: nothing gained in the last 15,000 steps. The first training-time evaluation
  lapping 5 of 5 came at 15,000 steps (seed 1; 4 of 5 at 20,000), 30,000 (seed 2, which
  drove the dead-straight line of the directed rows, |omega| 0, 0.87 m off the road, at
  5,000, 10,000 and 15,000 steps) and never (seed 0); the recipe without the stack did so at
  20,000, 15,000 and 10,000 steps on the AVX2 CPU and laps in 100 / 100 / 100 % of the
  episodes at 35,000 steps on both CPUs it ran on (docs/results/learning, docs/results/avx2).
  On other maps seeds 1 and 2 lap loop in every episode and town in 60 and 80 %, and circle on
  zigzag (0 %), as the recipe's agents do; seed 0 leaves the road on all three. Two earlier
  single seeds agree that the stack is no sure speed-up: one on the AVX2 CPU lapped in 5 of 5
  training-time episodes at 10,000 steps, one on the Intel CPU had no lap at 30,000 (both run
  folders lost with their machines). It also costs a little more per update (the first
  convolution reads 9 channels: 0.35 s against 0.31 s for the CNN's forward and backward pass
  on 64 frames under bf16 here). Three seeds are few, but none laps more often than the recipe's
  and one fails where no recipe seed has: the DrQ recipe keeps one frame.

  **LayerNorm + tanh on the CNN's features: as good as the recipe, not better.** All three
  seeds lap in 20 of 20 seeded episodes at the full 35,000 steps (best.pt at 20,000, 35,000
  and 35,000 steps; on another CPU, notes): 28.5 lane metres, 28.1 net, |lateral| 3.4 cm,
  |omega| 0.56 rad/s, no episode ending early. The DrQ recipe without it (docs/results/learning,
  Intel CPU): 100 / 100 / 100 %, 28.6 lane metres, 28.2 net, 3.5 cm, 0.56 rad/s. It does not
  take the U-turns out either: turned back in 42 % of the episodes (the recipe: 40 %, its 8
  clockwise starts). Nor does it learn faster in these three seeds: the first training-time
  evaluation lapping 5 of 5 came at 10,000, 20,000 and 15,000 steps (the recipe on the AVX2 CPU:
  20,000, 15,000 and 10,000). On the way, seed 1 drove the dead-straight line of the directed
  rows at 5,000 steps (|omega| 0, 0.87 m off the road) and circled at 15,000 (23.5 lane metres,
  3.4 net, |omega| 1.98 rad/s), seed 2 hit the same object about 8.5 m into every evaluation
  episode at 5,000 and 10,000 steps; from 20,000 steps on every evaluation of every seed lapped
  5 of 5. On other maps it carries over as the recipe does: laps on loop in every episode of
  every seed, circles on zigzag (0 %, 4.4 net metres), on town 80 / 80 / 60 % (the recipe: 80 /
  80 / 80 %), with 2 of 15 town episodes ending in a collision. The two-seed first look at
  10,000 steps (seed 0 lapping in 19 of 20 there) was the best seed, not the row. So the DrQ
  recipe stays as it is: `algo.layer_norm=true` stays an option for pixels (no harm in these
  three seeds), not a lever.

  **A pre-tanh penalty (weight 1.0): off the tanh's corner, and it drives worse.** On another
  CPU (notes). It does what it is for: the share of action components past |0.99| was 0.00
  over all of training in every seed (`actor_saturated` in each run's train.jsonl). But the
  dead-straight line it was meant to break came anyway, unsaturated: at 5,000 steps every seed
  drove nearly straight off the road (|omega| 0.08-0.10 rad/s, 0.8-1.3 m), and seed 0 did so
  at every training-time evaluation to the end (|omega| at most 0.24 rad/s, never past 1.7 m).
  Seeds 1 and 2 began to steer later; the first training-time evaluation lapping 5 of 5 came
  at 20,000 steps (seed 1); seed 2's lapped 4 of 5 at 30,000 steps and none at 35,000; seed 0
  never lapped (the recipe without the penalty: 5 of 5 in every seed by 20,000 steps on the
  AVX2 CPU). Under the report's protocol the row laps in 0 / 60 / 55 % of the 20 episodes
  (best.pt at 5,000, 35,000 and 30,000 steps; the recipe: 100 / 100 / 100 %): seed 0 leaves
  the road within 0.9 m in every episode; seed 1 turns hard (|omega| 1.79 rad/s against the
  recipe's 0.56; 8 of 20 episodes end, 7 off the road and 1 in a collision); seed 2 laps in 11
  and leaves the road in 9 (|lateral| 8.8 cm). Where it laps it is slow, as on the encoded
  lane recipe (docs/results/avx2: 21.9-23.7 net lane metres against 28.4-28.7): seed 1's
  training-time evaluations that lapped drove 20.4-21.7 lane metres per 1000-step episode,
  the recipe 28.5 under the protocol (docs/results/avx2). The latest checkpoints under the same protocol (`python
  scripts/evaluate.py run=RUNS/pixels_drq_pre_s$s checkpoint=latest.pt`): seed 0's lapped in 7
  of 20 (8.2 lane metres, 10.2 cm, 0.34 rad/s, 13 off the road), seed 2's in none (off the
  road after 1.3 m): best.pt kept by driving kept the one checkpoint of seed 2 that drove. On
  other maps seeds 1 and 2 lap loop in every episode and town in 80 and 40 % (one of seed 2's
  5 town episodes ends in a collision), zigzag in none; seed 0 leaves the road on all three. Our
  reading, not measured: the action space is symmetric around the middle of the wheel range,
  so a pre-tanh output pulled towards 0 is both wheels at one middle speed, straight ahead and
  slower: the penalty pulls towards the line it was meant to break, and towards half speed.
  So the DrQ recipe keeps no penalty; against the saturated corner something else is needed
  (left to try: a penalty on the distance to the nearest corner only, or a wider exploration
  noise early).

  **DrQ shifts with 1-step returns: one seed laps, late; the 3-step returns are needed.** On
  another CPU (notes). Under the report's protocol the row laps in 100 / 90 / 0 % of the 20
  episodes (best.pt at 30,000, 35,000 and 5,000 steps; the recipe with its 3-step returns: 100 /
  100 / 100 %). The first training-time evaluation lapping 5 of 5 came at 30,000 steps (seed 0,
  after 1 of 5 at 10,000 and none at 15,000-25,000; at 35,000 every episode ended again,
  after 2.4 m on average), never for seed 1 (no lap until 4 of 5 at 35,000, its last) and never for seed 2, which
  drove the dead-straight line of the directed rows (|omega| 0, 0.87 m off the road) at all
  seven; the recipe did so in every seed by 20,000 steps on the AVX2 CPU. Seed 0's best.pt drives
  clean laps: 28.0 lane metres with the net equal (turned back in none of the 20 episodes, where
  the recipe turns around in its 8 clockwise starts), |lateral| 5.3 cm, |omega| 0.63 rad/s. Seed
  1's is less clean: 24.3 lane metres, 21.2 net (turned back in 3 of 20), 11.6 cm,
  1.13 rad/s, 2 of 20 episodes ending in a collision. On other maps seeds 0 and 1 lap loop in
  every episode, town in 80 and 0 %, zigzag in none; seed 2 leaves the road on all three. With
  the plain pixel recipe (neither lever: 40 % in its one seed, docs/results/learning) this says
  the shifts alone are not what made the recipe drive. The other half of the question is the
  next row.

  **3-step returns without the DrQ shifts: laps, but late and less clean; the shifts are
  needed too.** On another CPU (notes). Under the report's protocol the row laps in 100 / 100 /
  75 % of the 20 episodes (best.pt at 20,000, 35,000 and 15,000 steps; the recipe with both
  levers: 100 / 100 / 100 %). Only seed 1 drives as the recipe does: 28.1 lane metres, 26.1 net,
  |lateral| 3.8 cm, |omega| 0.70 rad/s (the recipe: 28.6, 28.2, 3.5 cm, 0.56 rad/s). Seed 0
  laps in every episode but turns back in all 20 (lane metres 2.0-11.8 above the net in each;
  25.8 lane, 19.4 net) at |omega| 1.41 rad/s; seed 2 laps in 15, and 5 end early (3 off the
  road, 2 in a collision), at 10.1 cm |lateral|. Turned back: 100 / 70 / 40 % (the recipe:
  40 %, its 8 clockwise starts). The first training-time evaluation lapping 5 of 5 came at
  20,000 steps (seed 0, which lapped in none of the three after it, its net lane metres 3.5-3.7
  against 20.6-24.6 lane metres, at |omega| 1.8-2.2 rad/s), 15,000 (seed 1, and every one after
  it) and never (seed 2: 4 of 5 at 15,000, 20,000 and 30,000 steps); the recipe did so in every
  seed by 20,000 steps on the AVX2 CPU. On other maps seeds 1 and 2 lap loop in every episode
  and town in 80 %, seed 0 loop in none (18.5 lane metres, 2.1 net) and town in 60 %; zigzag in
  none. So the two levers are not alike: without the 3-step returns two seeds lap (one of them
  first at 35,000 steps) and one never steers; without the shifts all three lap, but one turns
  back in every episode and one ends a quarter of them early. The recipe keeps both.

  **The PD expert's warm-up: no sooner by 30,000 steps, a first look, not a row.** The recipe
  with `train.warmup.policy=expert` (the PD expert with noise drives the 1,000 warm-up steps:
  two full 500-step episodes, returns 167 and 163 in seed 0; `# pixels_drq_exp_s$s`, seeds 0-2,
  the frozen tree and AVX-512 machine of the frame-stack to no-shift rows, three at a time beside that
  session's evaluations and the test suite) reached its 30,000-step checkpoints; the machine
  was reset before the last 5,000 steps, and the run folders went with it: no protocol
  evaluation and no archive. Its training-time evaluations (5 episodes each; laps in 5 / lane
  metres / net lane metres / |omega| rad/s), as the session read them from the runs' eval.jsonl:

  | step | seed 0 | seed 1 | seed 2 |
  |---|---|---|---|
  | 5,000 | 0 / 0.8 / 0.8 / 0.53 | 0 / 0.9 / 0.9 / 0.00 | 0 / 1.2 / 1.2 / 0.49 |
  | 10,000 | 1 / 6.0 / 5.3 / 2.71 | 0 / 0.8 / 0.8 / 0.06 | 0 / 24.8 / 3.9 / 1.45 |
  | 15,000 | 0 / 1.3 / 1.3 / 0.32 | 5 / 27.8 / 27.8 / 0.66 | 0 / 23.8 / 3.5 / 2.10 |
  | 20,000 | 5 / 23.9 / 23.9 / 1.22 | 5 / 26.1 / 18.5 / 0.79 | 5 / 23.7 / 16.2 / 2.12 |
  | 25,000 | 5 / 24.0 / 24.0 / 0.55 | 5 / 28.1 / 27.4 / 0.75 | 0 / 23.9 / 3.2 / 2.01 |
  | 30,000 | 5 / 28.5 / 28.5 / 0.59 | 5 / 28.3 / 28.3 / 0.70 | 0 / 25.3 / 3.6 / 1.58 |

  The first evaluation lapping 5 of 5 came at 20,000, 15,000 and 20,000 steps (the recipe with
  its random warm-up: by 20,000 in every seed on the AVX2 CPU), so the expert's driving in the
  replay did not make the CNN drive sooner. Seed 1 drove the dead-straight line (|omega| 0.00)
  at 5,000 steps, as seeds of the other rows did with the random warm-up; seed 2 lapped 5 of 5
  at 20,000 steps and at 25,000 and 30,000 drove 23.9 and 25.3 lane metres per episode with 3.2
  and 3.6 of them net (turned back, at |omega| 1.6-2.0 rad/s) and no lap. With the state
  control's ablation (docs/results/learning: expert warm-up, first evaluation with >= 90 %
  laps at 3,000-5,000 steps against 2,000-6,000 without) nothing here asks for it: the recipe
  keeps its random warm-up. The encoded recipe's answer at its full budget and 3 seeds is in
  docs/results/avx2. A second try from scratch on a fresh AVX2 machine (no native bf16) ran
  at about 1 update per second per run with the three at a time (the CNN's update alone on
  one thread there: 1.70 per second in fp32 with channels-last, 0.22 under emulated bf16;
  `scripts/benchmark.py agent num_threads=1 pixel_batches=64 vector_batches=64`), one update
  per two env steps, so about 5 hours for 35,000 steps: it was stopped after 7 minutes (1,700-1,800
  steps).
hydra:
  run:
    dir: outputs/results/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
