# python scripts/results_report.py --config-name results_avx2 runs_root=RUNS
# The main report's state, encoded and DrQ raw-CNN rows (docs/results/learning) retrained on another kind
# of CPU, from scratch (new frames, a new autoencoder), and archived beside the report
# (docs/results/avx2/data), so that it regenerates without the run folders.
runs_root: ???
out: docs/results/avx2
title: "The recipe on another CPU: the state, encoded and raw-CNN rows retrained on an AVX2 machine"
notes: |
  The main report (docs/results/learning) ran on an Intel CPU with AVX-512 and AMX-BF16. This
  one ran on an AMD EPYC with AVX2 only (2 shared cores, no GPU, torch 2.13.0+cpu, no native
  bf16: `torch.backends.cpu.get_cpu_capability()` says AVX2), one torch thread per process, two
  processes at a time. The same commands give other floating-point sums there, so a seed
  does not retrace its path on the other machine: what carries over is whether the recipe
  learns, not a seed's exact numbers. RUNS, DATA and AE_RUN stand for the folders the runs,
  frames and autoencoder were written to.

  How each row was made (seeds s = 0, 1, 2, and 3, 4 for encoded_tile_pp1, 0 and 1 for pixels_drq_tile_pp1; each run with `logger=none hydra.run.dir=RUNS/<row>_s<s>`),
  from a frozen tree at 0bdbac6:

  ```bash
  # the autoencoder: 20,000 frames of large_loop (30 % of the segments driven by the PD expert), 3 epochs
  python scripts/collect_frames.py collect.out_dir=DATA/frames_ll20k collect.total_frames=20000 collect.controller_fraction=0.3
  python scripts/pretrain_autoencoder.py pretrain.data_dir=DATA/frames_ll20k pretrain.epochs=3 pretrain.lr=1e-3 \
      pretrain.bf16=auto pretrain.channels_last=true pretrain.num_threads=1 hydra.run.dir=AE_RUN
  python scripts/train.py +recipe=state seed=$s                                                   # state_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt seed=$s       # encoded_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt reward=driving_tile_penalty seed=$s  # encoded_tile_s$s
  python scripts/train.py +experiment=paper_ddpg_encoded algo=td3_modified obs.checkpoint=AE_RUN/checkpoints/best.pt \
      train.total_steps=15000 eval.every=5000 eval.seed=1000000 checkpoint.every=5000 eval.video=false seed=$s  # paper_encoded_s$s
  python scripts/train.py +experiment=paper_ddpg_encoded algo=td3_modified reward=tile_penalty obs.checkpoint=AE_RUN/checkpoints/best.pt \
      train.total_steps=15000 eval.every=5000 eval.seed=1000000 checkpoint.every=5000 eval.video=false seed=$s  # paper_encoded_tile_s$s
  # a lever against the saturated actor: a pre-tanh penalty on the paper's settings, and on the recipe's tile penalty
  python scripts/train.py +experiment=paper_ddpg_encoded algo=td3_modified algo.preact_penalty=1.0 obs.checkpoint=AE_RUN/checkpoints/best.pt \
      train.total_steps=15000 eval.every=5000 eval.seed=1000000 checkpoint.every=5000 eval.video=false seed=$s  # paper_encoded_pp1_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt reward=driving_tile_penalty \
      algo.preact_penalty=1.0 seed=$s                                                     # encoded_tile_pp1_s$s
  # later, from a frozen tree at 4758774: the penalty on the lane recipe, and two more weights on the tile penalty
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt algo.preact_penalty=1.0 seed=$s  # encoded_pp1_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt reward=driving_tile_penalty \
      algo.preact_penalty=3.0 seed=$s                                                     # encoded_tile_pp3_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt reward=driving_tile_penalty \
      algo.preact_penalty=0.3 seed=$s                                                     # encoded_tile_pp03_s$s
  # the raw CNN (DrQ recipe) with the tile penalty and the pre-tanh penalty, seeds 0 and 1: first run to 15,000 steps
  # (the budget `+recipe=pixels_drq` had then: it inherited the plain pixel recipe's; it now sets its own 35,000),
  # then continued with the same overrides and `train.total_steps=35000 train.resume=true` (replay included)
  python scripts/train.py +recipe=pixels_drq reward=driving_tile_penalty algo.preact_penalty=1.0 seed=$s  # pixels_drq_tile_pp1_s$s
  # later, from the same frozen tree: the recipe without the speed floor (the agent picks its speed)
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt env.kwargs.wheel_low=0.0 \
      env.kwargs.wheel_high=1.0 seed=$s                                                   # encoded_free_s$s
  # later, from a frozen tree at 7e2dad2: the raw CNN (DrQ recipe) with the lane reward, seeds 0-2, two runs at a time
  # (35,000 steps, the recipe's budget; each stopped and resumed with `train.resume=true` once or twice, replay
  # included); the row "first 20,000 steps" is each run as it stood at its 20,000-step checkpoint (the issue's
  # 3-hour budget), copied aside while the run went on:
  python scripts/train.py +recipe=pixels_drq seed=$s                                      # pixels_drq_s$s
  python - RUNS/pixels_drq_s$s RUNS/pixels_drq20k_s$s 20000 <<'EOF'                     # pixels_drq20k_s$s
  import json, shutil, sys; from pathlib import Path
  src, dst, step = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3])
  (dst / "checkpoints").mkdir(parents=True); shutil.copytree(src / ".hydra", dst / ".hydra")
  for name in ("best.pt", "latest.pt"):  # latest.pt: the step-20,000 checkpoint (copied before step 25,000)
      shutil.copy2(src / "checkpoints" / name, dst / "checkpoints" / name)
  for name in ("train.jsonl", "eval.jsonl"):
      (dst / name).write_text("".join(l for l in open(src / name) if json.loads(l)["step"] <= step))
  log = open(src / "train.log").read().splitlines(True)  # up to the checkpoint at `step`
  end = next(i for i, l in enumerate(log) if f"checkpoint at step {step}:" in l)
  (dst / "train.log").write_text("".join(log[:end + 1]))
  EOF
  # later (2026-12-22), on a fresh machine of the same kind, from a frozen tree at 0da4dfa: new frames and a
  # new autoencoder by the same two commands (hydra.run.dir=AE_RUN2), the recipe again and the recipe with
  # the PD expert's warm-up, each seed's two runs side by side; then the state control and the
  # no-speed-floor row again (each: two, then one beside evaluations)
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN2/checkpoints/best.pt seed=$s      # encoded_ae2_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN2/checkpoints/best.pt \
      train.warmup.policy=expert seed=$s                                                  # encoded_ae2_exp_s$s
  python scripts/train.py +recipe=state seed=$s                                                   # state_r2_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN2/checkpoints/best.pt env.kwargs.wheel_low=0.0 \
      env.kwargs.wheel_high=1.0 seed=$s                                                   # encoded_ae2_free_s$s
  python scripts/results_report.py --config-name results_avx2 runs_root=RUNS        # this page
  ```

  `pretrain.bf16=auto` is off on this CPU (the main report's autoencoder ran with bf16 on its
  AMX CPU). `+recipe=encoded` is the recipe as it now is (3-step returns, beta 15): its rows
  compare with the main report's "Encoded TD3 (recipe, 3-step returns, beta 15)" rows. There:
  laps 100 % (100/100/100), 28.6 net lane m, |lateral| 1.7 cm, |omega| 0.68 rad/s, 4 ± 2 wall
  min; with the tile penalty 0 % (off the road within 0.7 m); the state control 100 %, 28.2 m,
  1.8 cm, 9 ± 10 min; the paper's settings 0 % (1.1 m) with the lane reward and 100 % (27.5 m,
  weaving at 1.96 rad/s) with the tile penalty.

  Laps are counted as `driving/training/metrics.py` counts them since ed5c605: an entry into
  the start tile after covering half the map's tiles and travelling round them
  (`LAP_MIN_TRAVEL`); before it, driving out over half the loop, turning and coming back also
  counted. Every cached evaluation of this page was checked for it: an episode counted as a
  lap with less than one lap's net lane metres (14 m) can change, and only five runs had one
  (paper_encoded_s2, paper_encoded_tile_s2 and paper_encoded_pp1_s0-2). Evaluated again under
  the new count, the first two are unchanged; the pre-tanh row's seeds 0 and 2 lost 1 and 6
  laps of 20 (below), seed 1 none (its out-and-back episodes had ended off the road).
refresh_missing_metrics: false
num_threads: 1       # torch threads (one: see driving/commands/__init__.py); null: every core
protocol:  # the protocol of docs/results/learning (conf/results.yaml)
  episodes: 20
  seed: 1000000
  max_episode_steps: 1000
rows:
  "State TD3 (recipe, control)": [state_s0, state_s1, state_s2]
  "Encoded TD3 (recipe), lane reward": [encoded_s0, encoded_s1, encoded_s2]
  "Encoded TD3 (recipe), tile penalty": [encoded_tile_s0, encoded_tile_s1, encoded_tile_s2]
  "Encoded TD3 (paper settings), lane reward": [paper_encoded_s0, paper_encoded_s1, paper_encoded_s2]
  "Encoded TD3 (paper settings), tile penalty": [paper_encoded_tile_s0, paper_encoded_tile_s1, paper_encoded_tile_s2]
  "Encoded TD3 (paper settings, pre-tanh penalty 1.0), lane reward": [paper_encoded_pp1_s0, paper_encoded_pp1_s1, paper_encoded_pp1_s2]
  "Encoded TD3 (recipe, pre-tanh penalty 1.0), tile penalty": [encoded_tile_pp1_s0, encoded_tile_pp1_s1, encoded_tile_pp1_s2,
                                                                encoded_tile_pp1_s3, encoded_tile_pp1_s4]
  "Encoded TD3 (recipe, pre-tanh penalty 1.0), lane reward": [encoded_pp1_s0, encoded_pp1_s1, encoded_pp1_s2]
  "Encoded TD3 (recipe, pre-tanh penalty 3.0), tile penalty": [encoded_tile_pp3_s0, encoded_tile_pp3_s1, encoded_tile_pp3_s2]
  "Encoded TD3 (recipe, pre-tanh penalty 0.3), tile penalty": [encoded_tile_pp03_s0, encoded_tile_pp03_s1, encoded_tile_pp03_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), lane reward": [pixels_drq_s0, pixels_drq_s1, pixels_drq_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), lane reward, first 20,000 steps": [pixels_drq20k_s0, pixels_drq20k_s1,
                                                                                       pixels_drq20k_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, pre-tanh penalty 1.0), tile penalty": [pixels_drq_tile_pp1_s0, pixels_drq_tile_pp1_s1]
  "Encoded TD3 (recipe, no speed floor: wheels in [0, 1]), lane reward": [encoded_free_s0, encoded_free_s1, encoded_free_s2]
  "State TD3 (recipe, control), rerun on a fresh machine": [state_r2_s0, state_r2_s1, state_r2_s2]
  "Encoded TD3 (recipe), lane reward, rerun on a fresh machine": [encoded_ae2_s0, encoded_ae2_s1, encoded_ae2_s2]
  "Encoded TD3 (recipe, no speed floor: wheels in [0, 1]), lane reward, rerun on a fresh machine": [encoded_ae2_free_s0,
      encoded_ae2_free_s1, encoded_ae2_free_s2]
  "Encoded TD3 (recipe, PD expert warm-up), lane reward": [encoded_ae2_exp_s0, encoded_ae2_exp_s1, encoded_ae2_exp_s2]
grid:  # the paper's two questions for embeddings: reward x settings; cells name rows above.
  "Encoded (+recipe=encoded: 3-step returns, beta 15)":
    "lane reward, recipe": "Encoded TD3 (recipe), lane reward"
    "tile penalty, recipe": "Encoded TD3 (recipe), tile penalty"
    "lane reward, paper settings": "Encoded TD3 (paper settings), lane reward"
    "tile penalty, paper settings": "Encoded TD3 (paper settings), tile penalty"
generalisation:  # the reruns and the expert row only: the other rows' checkpoints went with their machine
  maps: [zigzag, loop, town]
  episodes: 5
  rows: ["State TD3 (recipe, control), rerun on a fresh machine",
         "Encoded TD3 (recipe), lane reward, rerun on a fresh machine",
         "Encoded TD3 (recipe, no speed floor: wheels in [0, 1]), lane reward, rerun on a fresh machine",
         "Encoded TD3 (recipe, PD expert warm-up), lane reward"]
gifs: true
conclusions: |
  ## What the runs say (written for the runs above)

  **The recipe carries over to the other CPU; the paper's settings do not repeat themselves.**

  - State control: laps in 20 of 20 episodes in 3 of 3 seeds, 28.3 net lane metres, |lateral|
    1.9 cm, |omega| 0.86 rad/s, 7-9 wall minutes per 30,000-step run (the main report: 100 %,
    28.2 m, 1.8 cm, 0.84 rad/s, 9 ± 10 min). The issue's target (>= 95 % of 20 episodes,
    <= 10 min, 3 of 3 seeds) holds here too.
  - Encoded recipe: 100 % in 3 of 3 seeds, 28.6 net lane metres, |lateral| 1.7 cm, |omega|
    0.67 rad/s (the main report's beta-15 row: 100 %, 28.6 m, 1.7 cm, 0.68 rad/s). The first
    seed took about 21 minutes from nothing: 2.5 min to collect the 20,000 frames, 10.4 min to
    pretrain the autoencoder (fp32: bf16 is off on this CPU; validation MSE 0.0029, a linear
    probe recovers lane distance at R^2 0.85 and heading at 0.76), 8 min of training; every
    further seed 7-10 min. The issue's 30-minute target holds here too.
  - The recipe with the tile penalty: off the road within 0.7 m in every episode of every
    seed (0 %), as on the other CPU and as the paper found: with a -10 terminal, ending the
    episode is cheaper than the penalty of the tiles ahead.
  - The paper's settings, the same commands: lane reward 33 % (0/0/100: one seed spins,
    |omega| 4.9 rad/s, one creeps 1 m, one laps weaving at 2.2 rad/s), where the main
    report's three seeds lapped in none; tile penalty 82 % (60/90/95, |lateral| 11 cm), where
    they lapped 100/100/100. On the two CPUs a seed's run ends elsewhere (float noise in the
    sums, amplified by training); the recipe's rows lap in every seed on both, the paper's
    settings' rows land anywhere from spinning to lapping. So three seeds of the paper's
    settings say little about them on their own, and the recipe's verdict does not depend on
    the machine.

  **The raw CNN laps here too, within the 3-hour budget: 3 of 3 seeds (DrQ recipe, lane
  reward, each run as it stood at 20,000 steps).** Laps in 100 / 100 / 100 % of the 20
  episodes, 25.0 / 28.1 / 28.0 net lane metres, mean |lateral| 3.0 / 4.1 / 5.8 cm, mean |omega| 0.98 / 0.57 / 0.55 rad/s, no episode
  terminated; best.pt from 20,000 / 20,000 / 15,000 steps. Wall time to 20,000 steps: seeds 0
  and 1 about 140 minutes each, two at a time (their logs' 159 and 160 minutes hold 18.4
  minutes in which both were paused with SIGSTOP while CI ran on a clean clone); seed 2 112
  minutes, beside a frame-stack run for 45 of them (and the test suite twice), alone (that
  run paused) for the rest. In
  the training-time evaluations (5 episodes each, every 5,000 steps) seed 0 left the road at
  5,000 and 10,000 steps and drove circles at 15,000 (25.5 lane metres, 3.8 net), which these
  runs' best-checkpoint criterion (clean lane metres, the default then) kept as its best.pt
  until 20,000; seed 1 first lapped at 15,000, seed 2 at 10,000. The main report's DrQ row
  (Intel, 35,000 steps): 100 / 100 / 100 %, 28.2 net, 3.5 cm, 0.56 rad/s. The issue's pixel
  target (laps in >= 80 % of 20 seeded episodes within 3 h wall) holds in 3 of 3 seeds here;
  the runs went on to the recipe's 35,000 steps (below). Seeds 1 and 2 count as turned back in the 8
  clockwise starts of the 20 (40 %), as the main report's DrQ seeds; seed 0 in all 20: its
  lane metres exceed its net lane metres by 0.5-4.4 m in every episode (27.4 against 25.0 on
  average), and in three episodes probed step by step it reached |omega| 5.9 rad/s (not
  examined further).

  **At the recipe's 35,000 steps the three seeds drive alike.** Laps in 100 / 100 / 100 % of
  the 20 episodes, 28.2 / 28.2 / 28.0 net lane metres (28.5 / 28.5 / 28.4 lane metres), mean
  |lateral| 3.3 / 3.3 / 5.8 cm, mean |omega| 0.57 / 0.57 / 0.55 rad/s, no episode terminated;
  best.pt from 35,000 / 35,000 / 15,000 steps (seed 2's training-time evaluations after 15,000
  scored 28.48-28.52 clean lane metres, just under its 28.54 there, so best.pt stayed). The main report's DrQ row (Intel, the same 35,000 steps): 100 / 100 / 100 %, 28.2 net,
  3.5 cm, 0.56 rad/s: the row carries over to this CPU to within a few millimetres of lateral
  error once each seed's best.pt is a 35,000-step one. Seed 0's extra lane metres of the
  20,000-step row are gone (28.5 lane against 28.2 net, like the other two); all three count as
  turned back in the 8 clockwise starts (40 %), as on the other CPU. Seed 2's 35,000-step
  latest.pt, evaluated the same way (`python scripts/evaluate.py run=RUNS/pixels_drq_s2
  checkpoint=latest.pt`), centres better than its best.pt: 100 % of laps, 28.1 net lane metres,
  3.4 cm, 0.56 rad/s. Wall minutes in the row count every resumed segment of a run's log: each
  ran two at a time for most of its steps (seeds 0 and 1 over two sessions, each stopped and
  resumed at 20,000 steps, their logs holding 18.4 minutes of SIGSTOP pauses; seed 2 resumed at
  25,000, beside the frame-stack run and the test suite part of the time), 196-249 minutes
  against 80-115 on the quieter Intel machine: past the 3-hour budget, which the 20,000-step
  row meets.

  **A pre-tanh penalty (`algo.preact_penalty=1.0`) on the paper's settings: not a lever to
  keep.** It does what it is for: the share of action components past |0.99| over training
  fell to 0.01-0.02 (0.52-0.71 in the paper-settings runs without it; `actor_saturated` in
  each run's train.jsonl). Laps went from 33 % (0/0/100) to 42 % (60/0/65; 53 % and 65/0/95 under
  the lap count before it required travel round the loop: seeds 0 and 2 drove out, turned
  and came back in 1 and 6 of their episodes) with intervals that overlap almost entirely,
  while the driving got worse: |lateral| 21 cm against 7.5, 40 % of
  episodes terminated against none, return -1689 against -514. The saturated corner is not
  what keeps the paper's settings from driving, and the saturation share is no failure sign
  by itself: the recipe's encoded agents, which lap in every episode, spent 70-80 % of their
  action components past |0.99| (both wheels at the speed floor's 0.75 on the straights).

  **The same penalty on the recipe's tile-penalty row: four seeds of five now drive.**
  Without it each seed's actor sat in the tanh corner (saturated share 1.0 / 0.66 / 0.96 over
  training; seed 0 drove dead straight off the road, |omega| 0.00) and every episode ended off
  the road within 0.7 m. With it (share 0.00 in all five; seeds 3 and 4 were added after the
  first three, to see whether two of three holds) the seeds lap in 55 / 90 / 0 / 85 / 45 % of
  the 20 episodes (|lateral| 3-6 cm in the four that drive); seed 2 still leaves the road (its
  best.pt is the 5,000-step one). Under this reward driving scores below leaving: the lapping
  seeds' returns are -1705 to -3783 (each revisit of a tile costs its visit count, and a
  1000-step episode laps about twice), the ones that leave the road +131 to +203; best.pt is
  kept by clean lane metres, not by return, and the driving seeds' best.pt were their 10,000-
  or 15,000-step ones. So the paper's claim (the tile penalty makes the agent leave the lane)
  holds for the reward's ranking, but what first stopped the recipe's agent was the saturated
  corner. One weight; the DrQ pixel tile-penalty seeds drove dead straight too, so the pixel
  row was the next to try (below).

  **Two more weights, and the penalty on the lane recipe (added later, from a tree at
  4758774).** With the tile penalty, weight 3.0 laps in 40 / 60 / 60 % of the episodes (seeds
  0-2; |lateral| 4-16 cm, |omega| 0.9-1.3 rad/s) and weight 0.3 in 0 / 100 / 35 %; weight 1.0
  above 55 / 90 / 0 / 85 / 45 %. So 9 of 11 penalised seeds lap in some of their episodes,
  against 0 of 3 without the penalty, and one of eleven in every episode: no weight makes the
  tile penalty a reliable reward, the ranking above (the seeds that leave score +131 to +203, the ones
  that lap -1705 to -4528) still pulls every seed towards the road's edge, and which seed falls depends on
  the seed more than on the weight (seed 0 leaves at 0.3 and laps in 55 and 40 % at 1.0 and
  3.0; seed 2 leaves at 1.0 and laps in 35 and 60 % at 0.3 and 3.0). On the
  lane reward the penalty costs speed and nothing else: 100 % of laps in 3 of 3 seeds, mean
  lateral error 1.3-1.6 cm (1.5-1.9 without), mean |omega| 0.70-0.74 rad/s, but 21.9-23.7 net
  lane metres per 1000-step episode against 28.4-28.7: pulled towards a pre-tanh of 0, each wheel sits near
  the middle of the speed floor's [0.25, 0.75] instead of at its top (saturated share 0.00
  against 0.70-0.80 without). It stays an option (`algo.preact_penalty`), not the recipe's
  default: the recipe's lane reward is faster without it and its tile penalty is unreliable
  with it.

  **The penalty on the raw CNN (DrQ recipe) with the tile penalty: no drive in 35,000 steps.**
  Two seeds, 35,000 steps each (the DrQ recipe's budget, about 214 wall minutes per run in three
  processes: 15,000 steps, then resumed twice with `train.total_steps=35000 train.resume=true`,
  replay included; two at a time, 1.3-1.5 updates/s): the actor never saturated (share 0.00
  over all of training) and neither seed drove a clean lane metre at any of its seven
  evaluations (5,000 to 35,000 steps). best.pt stayed the 5,000-step one (a tie kept first)
  and leaves the road after 1.2 m in all 20 episodes (0 % of laps, |lateral| 11-14 cm). The
  35,000-step checkpoints, evaluated the same way (`python scripts/evaluate.py
  run=RUNS/pixels_drq_tile_pp1_s$s checkpoint=latest.pt`), do no better: off the road in all 20
  episodes after 0.9 m (seed 0, |omega| 0.09 rad/s: nearly dead straight again) and 1.2 m
  (seed 1, 0.39 rad/s), within 1.2-1.6 s. So the penalty that made four of five encoded
  tile-penalty seeds lap does not make the pixel agent drive: from pixels the tile penalty's
  cheap exit wins within 5,000 steps whether the actor saturates or not, as the paper found
  (the unpenalised DrQ tile-penalty seeds of the main report: 5 / 0 / 0 % of laps, best.pt at
  5,000 in all three).

  **Without the speed floor the recipe's agent drives at top speed (3 seeds).** Wheels in
  [0, 1] (`env.kwargs.wheel_low=0.0 env.kwargs.wheel_high=1.0`; the agent may stop, creep or
  spin): laps in 75 / 100 / 100 % of the episodes, 30.7 / 38.1 / 38.1 net lane metres per
  1000-step episode (about 1.14 m/s, the wheels' top speed is 1.2; with the floor 28.6 m),
  mean |lateral| 1.3-2.3 cm, |omega| 0.83-1.02 rad/s, 6-6.5 wall minutes per 15,000-step run. Seed
  0 ends 5 of its 20 episodes in a collision (on the road: the axle point never left it) and
  laps in the other 15. None stands still, creeps or spins: with the recipe's reward (the -10
  terminal added, beta 15) going fast is what pays, and the speed floor only narrows the
  range. The main report's single seed of the earlier recipe did the same (95 %, 34.8 m,
  1.1 m/s).

  **The PD expert's warm-up on the encoded recipe: laps as well and more precisely, but later,
  and two seeds of three turn back (3 seeds, added later).** On a fresh machine of the same
  kind (notes) the frames, the autoencoder (validation MSE 0.0029, probe R^2 0.85 and 0.76, as
  before; 1.9 minutes to collect, 8.4 to pretrain) and the recipe's three runs came out bit for
  bit as before: every training-time evaluation's return, and each seed's 20 episodes under the
  protocol, equal to the archived encoded_s0-2's (the row "rerun on a fresh machine": every
  column as the recipe row's but the wall minutes, 7 ± 1 against 8 ± 2). So the expert row
  shares the recipe row's autoencoder, and its runs ran beside the reruns, two at a time. With
  `train.warmup.policy=expert` (the PD expert with noise drives the 1,000 warm-up steps: two
  full 500-step episodes, returns 88-158) the three seeds lap in 20 of 20 episodes, as the
  recipe's do, at less than half its lateral error (|lateral| 0.71 / 0.49 / 0.75 cm against
  1.49-1.87) and for a higher return (731 / 768 / 655 against 537-614). But they turn more
  (|omega| 0.88-0.99 rad/s against 0.65-0.68), seeds 0 and 1 turn back in 12 of their 20
  episodes each (20.6 and 26.8 net lane metres; the recipe: 1 episode of 60), seed 2 drives
  slower (25.6 lane metres against 28.4-28.7), and they lap later: the first training-time
  evaluation lapping 5 of 5 came at 15,000, 10,000 and 5,000 steps, the recipe's at 5,000 in
  every seed. With the state control's ablation (no help at 6,000 steps, docs/results/learning)
  and the DrQ raw CNN's first look (no sooner by 30,000 steps, docs/results/pixel_levers), the
  recipe keeps its random warm-up.

  **On other maps (the reruns and the expert row, 5 seeded episodes per map; the other rows'
  checkpoints went with their machine), with net lane metres.** The state control's and the
  no-speed-floor row's reruns came out bit for bit as well (every evaluation metric and the
  protocol's episodes; trained at 0bdbac6 and 4758774 then, at 0da4dfa now; wall minutes 5-6
  against 6-9). All four rows lap `loop` in every episode (net lane metres 27.4-27.9 for the
  state control, 28.1 and 27.2 for the recipe and the expert row, 37.4-37.5 without the speed
  floor). On `town` (3- and 4-way intersections) the state control laps in 80 % of the
  episodes in every seed, the recipe in 80 / 80 / 60 %, the no-speed-floor agents in 80 / 60 /
  80 % and the expert-warm-up agents in 80 / 40 / 80 % (2 of seed 1's 5 episodes end in a
  collision in each of the last two rows, after 80-500 steps); no other episode ends. There the net lane
  metres show what the lane metres hide: the recipe drives more than 1 m back against its
  start's direction in 3 of its 15 episodes (two of seed 2's almost the whole episode: 23.4
  and 26.6 m), the expert-warm-up agents in 9 of 15, as on large_loop; the state control in
  none (at most 0.22 m, which the turned-back column's 5 cm counts in 2 of 15), the
  no-speed-floor agents in one (1.2 m, before a collision; the PD expert 0.1 m in one episode:
  where the two lane lookups choose different lanes at an intersection). On `zigzag`, an open
  road of 11 tiles that ends, the state control and one no-speed-floor seed (seed 2) drive off
  its end after 2.1-3.7 m in every episode, as the PD expert does (3.0 m), while no episode of
  the other encoded agents ends and none laps: each drives 20-35 lane metres per episode with
  0.1-4.5 of them net, so it turns around and drives the road back and forth.

  The share of saturated components per run (RUNS as above):

  ```bash
  python -c "import json,sys; [print(r, round(sum(s)/len(s), 2)) for r in sys.argv[1:] for s in [[json.loads(l)['actor_saturated'] for l in open(f'RUNS/{r}/train.jsonl') if 'actor_saturated' in l]]]" \
      paper_encoded_s0 paper_encoded_s1 paper_encoded_s2 paper_encoded_pp1_s0 paper_encoded_pp1_s1 paper_encoded_pp1_s2 encoded_s0 encoded_s1 encoded_s2 \
      encoded_tile_s0 encoded_tile_s1 encoded_tile_s2 encoded_tile_pp1_s0 encoded_tile_pp1_s1 encoded_tile_pp1_s2 \
      encoded_tile_pp1_s3 encoded_tile_pp1_s4 encoded_pp1_s0 encoded_pp1_s1 encoded_pp1_s2 \
      encoded_tile_pp3_s0 encoded_tile_pp3_s1 encoded_tile_pp3_s2 encoded_tile_pp03_s0 encoded_tile_pp03_s1 encoded_tile_pp03_s2 \
      pixels_drq_tile_pp1_s0 pixels_drq_tile_pp1_s1
  ```
hydra:
  run:
    dir: outputs/results/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
