# python scripts/results_report.py runs_root=RUNS out=docs/results/learning
# RUNS: the folder holding the run folders named below (each trained by the command in
# docs/results/learning/README.md); a row whose runs are missing is left out, with a warning.
defaults:
  - env@lane_env: lane_following   # for its held-out appearance set (lane_env.held_out_randomize)
  - _self_

runs_root: ???
out: docs/results/learning
title: "Agents that drive: the recipe, the paper's settings, and the comparison"
notes: |
  Everything here ran on this machine: 2 shared CPU cores, no GPU, torch 2.13.0+cpu, one torch
  thread per training, two trainings at a time (load average 3-8 throughout). RUNS and AE_RUN
  stand for the folders the runs were written to.

  The run folders of the rows below were on a machine that has since been reset (2026-12-16),
  before the report kept an archive: regenerating this report needs them retrained by the
  commands below. From then on the report archives each run's evaluations and curves beside
  it (`data/<run>/`), and reads a run folder that is gone from there. The PD expert rows
  below were driven under the env's default reward (the paper's lane reward, its -1000
  ending replacing the step), so their return column does not compare with the rows'; the
  report now drives them under the first row's reward.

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
  python scripts/train.py +experiment=paper_ddpg_encoded algo=td3_modified reward=tile_penalty obs.checkpoint=AE_RUN/checkpoints/best.pt \
      train.total_steps=15000 eval.every=5000 eval.seed=1000000 checkpoint.every=5000 eval.video=false seed=$s  # paper_encoded_tile_s$s
  python scripts/train.py +recipe=pixels seed=$s                                         # pixels_s$s
  python scripts/train.py +recipe=pixels reward=driving_tile_penalty seed=$s             # pixels_tile_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt env.kwargs.wheel_low=0.0 env.kwargs.wheel_high=1.0 seed=0  # encoded_free_speed_s0
  # the lane-pose autoencoder (same frames, an auxiliary lane head of weight 0.1) and its agents
  python scripts/pretrain_autoencoder.py pretrain.data_dir=DATA/frames_ll20k pretrain.epochs=3 pretrain.lr=1e-3 \
      pretrain.bf16=true pretrain.channels_last=true pretrain.num_threads=1 pretrain.lane_head_weight=0.1 hydra.run.dir=AE_LANE
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_LANE/checkpoints/best.pt seed=$s       # encoded_lanehead_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt replay.n_step=3 seed=$s      # encoded_n3_s$s
  python scripts/train.py +recipe=pixels_drq train.total_steps=100000 seed=0                 # pixels_drq_s0 (stopped after its 35,000-step checkpoint)
  python scripts/train.py +recipe=pixels_drq train.total_steps=35000 seed=$s                 # pixels_drq_s$s, s = 1, 2
  python scripts/train.py +recipe=pixels_drq reward=driving_tile_penalty train.total_steps=35000 seed=$s  # pixels_drq_tile_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt replay.n_step=3 train.total_steps=30000 \
      eval.criterion=centred_lane_distance_m seed=$s                                      # encoded_n3c30k_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt replay.n_step=3 algo.layer_norm=true seed=$s  # encoded_n3ln_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt replay.n_step=3 reward.beta=6 seed=$s  # encoded_n3b6_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt reward=driving_tile_penalty \
      reward.off_road_value=-1000 reward.collision_value=-1000 seed=$s                    # encoded_tile_t1000_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt replay.n_step=3 reward.beta=10 seed=$s  # encoded_n3b10_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_LANE/checkpoints/best.pt replay.n_step=3 reward.beta=6 seed=$s  # encoded_lhn3b6_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt replay.n_step=3 reward.beta=15 seed=$s  # encoded_n3b15_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt reward=driving_tile_penalty seed=$s  # encoded_r2_tile_s$s (the recipe as it now is)
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt replay.n_step=3 reward.beta=10 \
      algo.exploration_noise=0.3 train.exploration.final=0.05 train.exploration.decay_steps=15000 seed=$s  # encoded_n3b10dec_s$s
  # the paper's settings from raw pixels (15,000 steps, as paper_encoded)
  python scripts/train.py +experiment=paper_td3_modified train.total_steps=15000 eval.every=5000 eval.seed=1000000 \
      checkpoint.every=5000 eval.video=false seed=$s                                      # paper_pixels_s$s
  python scripts/train.py +experiment=paper_td3_tile_penalty train.total_steps=15000 eval.every=5000 eval.seed=1000000 \
      checkpoint.every=5000 eval.video=false seed=$s                                      # paper_pixels_tile_s$s
  # the recipe as it now is with collection overlapped (2 env workers) and, on the same quiet machine, in series
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt train.num_envs=2 train.overlap=true seed=$s  # encoded_ov2_s$s
  python scripts/train.py +recipe=encoded obs.checkpoint=AE_RUN/checkpoints/best.pt seed=0    # encoded_seqref_s0
  python scripts/results_report.py runs_root=RUNS out=docs/results/learning               # this page
  ```

  The encoded recipe changed in this report's last session: `+recipe=encoded` now has 3-step
  returns and beta 15 (the rows beta 15 and beta 10 say why). Every encoded row above ran the
  earlier recipe (n_step 1, beta 3): add `replay.n_step=1 reward.beta=3` to its command to
  reproduce it; the levers written in a command come on top of that. pixels_drq_tile_s0 ran
  its first 5,000 steps at b423fa3 and was resumed from that checkpoint at 3c6dc6e (the
  faster DrQ shift; the same update, bit for bit); pixels_drq_tile_s1 and s2 were stopped
  at their 10,000- and 5,000-step checkpoints and resumed from them (replay saved) at 3c6dc6e.

  Two columns came after most runs were evaluated: *net lane m*, the lane metres in the
  direction of travel the episode started in (the lane pose follows the heading, so a robot
  driving circles gains lane metres in both halves of each circle; net lane metres cancel
  them, while a U-turn and driving on the other way still counts), and *turned back*, the
  share of episodes whose lane metres exceed their net lane metres by more than 5 cm (a
  U-turn, circles, or creeping back and forth; an episode driven the start's way has the two
  equal). Every run of the main table was re-evaluated for them under the same protocol (the
  same best.pt, starts and episodes; what `refresh_missing_metrics=true` does). The other
  columns came out as before, except in rows first
  evaluated before 8e74322 (the frozen encoder's BatchNorm folded into its convolutions: the
  same embeddings to 1e-6), where a marginal episode can end otherwise and intervals move in
  their last digit (the 3-step, beta 6 and LayerNorm rows): the no-speed-floor
  agent's laps went from 90 to 95 % (one episode), the encoded lane-reward row's return from
  732 to 731 (|omega| 0.71 to 0.70), the paper-settings encoded row's from -505 to -506; and
  the plain pixel row's budget and wall clock now read 35,000 steps and 135 minutes, what
  its latest checkpoint says (resumed after its first evaluation; its best.pt is the
  15,000-step one). The generalisation and appearance tables were not rerun; their cells for
  the two read "-".

  The recipe (`conf/recipe/`): TD3 (twin critics, policy noise 0.2, delay 2), Adam 1e-4 / 1e-3,
  batch 64, Gaussian exploration 0.1, 1,000 random warm-up steps; the `driving` reward
  (alpha 1 on v.d, beta 3 on |l|, gamma 40 on the proximity penalty, a -10 terminal penalty
  *added* to the step instead of -1000 *replacing* it); wheel commands in [0.25, 0.75] (a
  speed floor); evaluation on fixed seeded starts every 5,000 steps; best.pt kept by clean lane
  metres (lane metres of episodes that did not terminate). Pixels: the paper's CNN shared by
  actor and critic (the critic trains it), bf16 autocast, channels_last, one update per two env
  steps. The paper's settings: -1000 terminal values that replace the step's reward, wheels in
  [0, 1], beta 10, the modified critic. Budgets: 30,000 env steps for the state control,
  15,000 for every encoded and pixel row (the paper trained 300,000). encoded_s0 was launched
  with a 30,000-step budget and stopped at its 15,000-step checkpoint (nothing in a run depends
  on its budget before it ends). pixels_s0 was resumed at 15,000 steps for the 3-hour
  budget, without its replay (replay.save was off then): it fell to no laps by 20,000 and
  stayed there to 35,000, where it was stopped (its best.pt is still the 15,000-step one;
  the recipes now save the replay). pixels_drq_s0 ran in one go and was stopped
  after its 35,000-step checkpoint (replay saved: `train.resume=true` continues it). The curves are the training-time evaluations (5 or 10
  episodes): state_s0's ran 500-step episodes (the recipe's 1000-step evaluations came after
  it), so its lane metres sit at half of the others'; every number in the tables comes from the
  one 1000-step protocol below.
# Rerun the cached evaluations (report_eval_*.json in the run folders) that predate a metric
# the lane metrics now report; left false, their cells for that metric read "-".
refresh_missing_metrics: false
num_threads: 1       # torch threads (one: see driving/commands/__init__.py); null: every core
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
  "Encoded TD3 (recipe, autoencoder with a lane-pose head)": [encoded_lanehead_s0, encoded_lanehead_s1, encoded_lanehead_s2]
  "Encoded TD3 (recipe, 3-step returns)": [encoded_n3_s0, encoded_n3_s1, encoded_n3_s2]
  "Encoded TD3 (recipe, 3-step returns, 30,000 steps, best.pt by centred metres)": [encoded_n3c30k_s0, encoded_n3c30k_s1, encoded_n3c30k_s2]
  "Encoded TD3 (recipe, 3-step returns, LayerNorm + tanh on the embedding)": [encoded_n3ln_s0, encoded_n3ln_s1, encoded_n3ln_s2]
  "Encoded TD3 (recipe, 3-step returns, lane-distance weight beta 6)": [encoded_n3b6_s0, encoded_n3b6_s1, encoded_n3b6_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns)": [pixels_drq_s0, pixels_drq_s1, pixels_drq_s2]
  "Encoded TD3 (recipe), tile penalty, terminal -1000 added": [encoded_tile_t1000_s0, encoded_tile_t1000_s1, encoded_tile_t1000_s2]
  "Encoded TD3 (recipe, 3-step returns, beta 10)": [encoded_n3b10_s0, encoded_n3b10_s1, encoded_n3b10_s2]
  "Encoded TD3 (recipe, 3-step returns, beta 6, lane-pose autoencoder)": [encoded_lhn3b6_s0, encoded_lhn3b6_s1, encoded_lhn3b6_s2]
  "Encoded TD3 (recipe, 3-step returns, beta 15)": [encoded_n3b15_s0, encoded_n3b15_s1, encoded_n3b15_s2]
  "Encoded TD3 (recipe, 3-step returns, beta 10, exploration 0.3 -> 0.05)": [encoded_n3b10dec_s0, encoded_n3b10dec_s1, encoded_n3b10dec_s2]
  "Encoded TD3 (recipe, 3-step returns, beta 15), tile penalty": [encoded_r2_tile_s0, encoded_r2_tile_s1, encoded_r2_tile_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), tile penalty": [pixels_drq_tile_s0, pixels_drq_tile_s1, pixels_drq_tile_s2]
  "Encoded TD3 (paper settings), tile penalty": [paper_encoded_tile_s0, paper_encoded_tile_s1, paper_encoded_tile_s2]
  "Raw CNN TD3 (paper settings), lane reward": [paper_pixels_s0, paper_pixels_s1, paper_pixels_s2]
  "Raw CNN TD3 (paper settings), tile penalty": [paper_pixels_tile_s0, paper_pixels_tile_s1, paper_pixels_tile_s2]
  "Encoded TD3 (the recipe now), 2 envs in workers while the learner updates": [encoded_ov2_s0, encoded_ov2_s1, encoded_ov2_s2]
  "Encoded TD3 (the recipe now), one env in series, run beside the 2-env rows": [encoded_seqref_s0]
grid:  # the paper's two questions: input x (reward, settings); cells name rows above.
  # The paper's settings do not use a recipe: one cell per input.
  "Raw CNN (+recipe=pixels_drq)":
    "lane reward, recipe": "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns)"
    "tile penalty, recipe": "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), tile penalty"
    "lane reward, paper settings": "Raw CNN TD3 (paper settings), lane reward"
    "tile penalty, paper settings": "Raw CNN TD3 (paper settings), tile penalty"
  "Raw CNN (+recipe=pixels, no DrQ)":
    "lane reward, recipe": "Raw CNN TD3 (recipe), lane reward"
    "tile penalty, recipe": "Raw CNN TD3 (recipe), tile penalty"
  "Encoded (+recipe=encoded: 3-step returns, beta 15)":
    "lane reward, recipe": "Encoded TD3 (recipe, 3-step returns, beta 15)"
    "tile penalty, recipe": "Encoded TD3 (recipe, 3-step returns, beta 15), tile penalty"
    "lane reward, paper settings": "Encoded TD3 (paper settings), lane reward"
    "tile penalty, paper settings": "Encoded TD3 (paper settings), tile penalty"
  "Encoded (the earlier recipe: 1-step returns, beta 3)":
    "lane reward, recipe": "Encoded TD3 (recipe), lane reward"
    "tile penalty, recipe": "Encoded TD3 (recipe), tile penalty"
generalisation:
  maps: [zigzag, loop, town]
  episodes: 5
  rows: ["State TD3 (recipe, control)", "Encoded TD3 (recipe), lane reward", "Raw CNN TD3 (recipe), lane reward",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns)"]
appearance:
  notes: |
    Issue 14's held-out test. The encoded recipe trained as above (clean frames, the plain
    autoencoder) against the same recipe trained with domain randomisation on
    (`env.kwargs.randomize.enabled=true`, the training ranges of conf/env/lane_following.yaml)
    on an autoencoder pretrained on randomised frames (20,000 frames, one appearance per
    teleport segment: `collect.reset_every_segment=true`). Both are evaluated on clean frames
    and on the held-out appearance set (`held_out_randomize`: darker, lower sun, stronger colour
    casts, more noise and blur, a shifted camera, 6 distractors; ranges outside training),
    10 seeded episodes of 500 steps (about one lap) each.

    ```bash
    python scripts/collect_frames.py collect.out_dir=DATA/frames_ll20k_rand collect.total_frames=20000 collect.controller_fraction=0.3 \
        collect.reset_every_segment=true env.kwargs.randomize.enabled=true
    python scripts/pretrain_autoencoder.py pretrain.data_dir=DATA/frames_ll20k_rand pretrain.epochs=3 pretrain.lr=1e-3 \
        pretrain.bf16=true pretrain.channels_last=true pretrain.num_threads=1 hydra.run.dir=AE_RAND
    python scripts/train.py +recipe=encoded obs.checkpoint=AE_RAND/checkpoints/best.pt env.kwargs.randomize.enabled=true seed=$s  # encoded_rand_s$s
    ```
  episodes: 10
  max_episode_steps: 500
  conditions:
    clean: {randomize: {enabled: false}}
    held-out appearance: {randomize: "${lane_env.held_out_randomize}"}
  rows:
    "Encoded TD3 (recipe), trained clean": [encoded_s0, encoded_s1, encoded_s2]
    "Encoded TD3 (recipe), trained with randomisation": [encoded_rand_s0, encoded_rand_s1, encoded_rand_s2]
    "Raw CNN TD3 (recipe), trained clean": [pixels_s0]
    "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), trained clean": [pixels_drq_s0, pixels_drq_s1, pixels_drq_s2]
ablations:
  threshold: 0.9
  notes: |
    One lever at a time on the state recipe (`+recipe=state`), 3 seeds each, an equal budget
    of 6,000 env steps (1,000 of them warm-up), evaluated every 1,000 steps on the 10 seeded
    starts and at the end on the 20 of the protocol; the table reads the weights at the end of
    the budget (results.json), not best.pt, so a lever that makes learning unstable shows. The
    state observation separates the learner from perception, so each lever's effect on the
    learning itself is measured in about a minute per run. Each cell:

    ```bash
    python scripts/train.py +recipe=state LEVER seed=$s train.total_steps=6000 eval.every=1000  # abl_state_<cell>_s$s
    ```
    base: none; n3: `replay.n_step=3`; expert: `train.warmup.policy=expert` (the PD expert
    with noise 0.3 drives the 1,000 warm-up steps); paperterm: `reward.terminal=replace
    reward.off_road_value=-1000 reward.collision_value=-1000`; nofloor: `env.kwargs.wheel_low=0
    env.kwargs.wheel_high=1`; ln: `algo.layer_norm=true`; decay: `algo.exploration_noise=0.3
    train.exploration.final=0.05 train.exploration.decay_steps=6000`; omega: `reward.omega_weight=0.1`;
    skip2: `env.kwargs.frame_skip=2`; b256: `algo.batch_size=256 algo.actor_lr=3e-4 algo.critic_lr=3e-4`.
  cells:
    base: [abl_state_base_s0, abl_state_base_s1, abl_state_base_s2]
    "n-step 3": [abl_state_n3_s0, abl_state_n3_s1, abl_state_n3_s2]
    "expert warm-up": [abl_state_expert_s0, abl_state_expert_s1, abl_state_expert_s2]
    "terminal -1000 replacing (paper)": [abl_state_paperterm_s0, abl_state_paperterm_s1, abl_state_paperterm_s2]
    "no speed floor": [abl_state_nofloor_s0, abl_state_nofloor_s1, abl_state_nofloor_s2]
    "LayerNorm + tanh": [abl_state_ln_s0, abl_state_ln_s1, abl_state_ln_s2]
    "exploration 0.3 -> 0.05": [abl_state_decay_s0, abl_state_decay_s1, abl_state_decay_s2]
    "|omega| penalty 0.1": [abl_state_omega_s0, abl_state_omega_s1, abl_state_omega_s2]
    "frame skip 2": [abl_state_skip2_s0, abl_state_skip2_s1, abl_state_skip2_s2]
    "batch 256, lr 3e-4 (CleanRL)": [abl_state_b256_s0, abl_state_b256_s1, abl_state_b256_s2]
gifs: true
conclusions: |
  ## What the runs say (written for the runs above)

  **Do agents drive?** Yes, with the recipe. The state control and the encoded agents drive
  about two laps of large_loop in every 1000-step evaluation episode, in 3 of 3 seeds each, and
  never leave the road. The state agents had their best checkpoint at 10,000 steps (about 3
  minutes into a run), the encoded agents at 5,000-10,000 steps. With the paper's settings
  (the -1000 terminal value that replaces the step's reward, wheels in [0, 1], beta 10), the
  same encoded TD3 on the same encoder and budget does not drive (the paper-settings row, 3
  seeds): it creeps 0.1-1.9 m in 1000 steps, mostly without leaving the road, the "stand still at the
  lane centre" optimum that a -1000 replacement makes safest, as the first session's presets
  showed. **Without the speed floor** (wheels in [0, 1], the agent chooses its speed; one seed)
  the recipe's agent drives faster, not slower: about 1.1 m/s (the wheels' top speed is 1.2),
  34.8 m per episode, laps in 95 % of the episodes with 1.9 cm mean |lateral|, but with
  |omega| 1.8 rad/s (steering harder at speed) and 5 % of its episodes ending off the road
  (90 % and 10 % in its first evaluation, before the encoder's BatchNorm was folded: one
  marginal episode of 20 ends the other way).

  **Raw CNN or embeddings?** At an equal budget of 15,000 env steps, embeddings: the encoded
  agents lap in every episode of all 3 seeds; the plain raw-CNN recipe (one seed, about 40
  minutes against about 13 for an encoded run) laps in 40 % of its episodes. But the raw CNN
  is not far behind once its critic cannot overfit pixels: with DrQ random shifts of every
  frame in every update and 3-step returns (`+recipe=pixels_drq`, 3 seeds, 35,000 steps) it
  laps in every training-time evaluation from 10,000 (one seed) or 20,000 steps (two seeds)
  on, and its best checkpoints (30,000-35,000 steps, about 95-110 minutes of a shared core)
  lap in 20 of 20 seeded episodes in 3 of 3 seeds, with 2.7-4.5 cm mean |lateral| and 0.56
  rad/s |omega|: the encoded agents' numbers. But they learned one way round the loop: 8 of
  the 20 seeded starts face clockwise, and in every one of those 8, in each of the 3 seeds, the
  DrQ agent turns around (7-130 cm in; the episode traced turned on the first curve) and laps
  counter-clockwise (turned back: 40 % of their episodes; net lane metres 28.1-28.3 against
  28.5-28.6). The lap counter counts a lap either way, so their 100 % stands, as a lap of the
  other lane. This is not a pixel trait: it comes with 3-step returns and a light
  lane-distance weight, which the DrQ recipe has (beta 3). The encoded agents with 3-step
  returns and beta 3 turn around in the same 8 starts in 3 of 3 seeds; with beta 6 or 10 in 1
  of 3, with the lane-pose autoencoder and beta 6 in 2 of 3, with LayerNorm in 2 of 3 (8 and 5
  of the 8), trained 30,000 steps in 3 of 3 (8, 8, 5); every encoded episode that turned back
  is one of the 8 (the turned-back column; the per-episode records in the runs' caches). The
  encoded recipe as it now is (3-step returns, beta 15; with one env or two), the earlier
  recipe (1-step returns, beta 3), beta 10 with decaying exploration and the state control
  (1-step returns) drive the way they start: 1 of their 320 episodes turned back. Why the
  counter-clockwise way, we did not test; it has the loop's left curves,
  whose lane centre has the larger radius (0.7 tile against 0.3 for a right curve). A DrQ run
  with beta 15 is the next lever to try. So the paper's reason to pretrain holds here as a
  matter of cost (an encoded agent drives after 5,000-10,000 steps and 6-15 minutes; the
  pixel agent after 10,000-20,000 and 40-60 minutes), not of what the agent can finally do.
  The DrQ agents also carry over to the other maps better than the plain pixel one (the
  generalisation tables).

  **Does the tile penalty help?** It depends on what ending an episode costs. With the
  recipe's reward (a -10 terminal penalty added to the step) it makes the agent leave the
  lane: 3 of 3 encoded seeds, the plain pixel seed and 3 of 3 DrQ pixel seeds (35,000 steps
  each, about 1.3-1.7 hours of a shared core) drive onto the next tile and off the road. Two
  DrQ seeds drive dead straight (both wheels at one command, |omega| 0) off the road 0.86 m
  and 1.1 s in, from every start and at every training-time evaluation of their 35,000 steps;
  the third reaches about 5 tiles and 3.5 m first (laps 5/0/0 %). With
  delta 0.2 and R 500 a new tile is worth +100 while each step on a tile costs 0.2 per step
  already spent there, so ending the episode on the next tile beats driving on when the
  ending costs 10. This is the paper's own finding (section 4.4: "ending the series of
  trajectories as soon as possible and leaving the lane"). But with the paper's own settings
  (the -1000 terminal value replacing the step's reward, wheels in [0, 1], beta 10, the
  modified critic) the same tile penalty makes the encoded agent drive, in 3 of 3 seeds: laps
  in 20 of 20 episodes each, 24-32 m per episode, where the lane reward alone leaves it
  creeping (0 %, 1.1 m). Against a -1000 ending, the +100 of a new tile is the one reward
  large enough to pay for moving. It drives worse than the recipe's agents, though: |omega|
  0.9-2.6 rad/s (recipe 0.6-0.7), |lateral| 2.2-5.9 cm. The terminal value is the lever, as
  the recipe's tile reward with a -1000 penalty *added* (nothing else changed; 3 seeds)
  shows: it stays on the road in 2 of 3 seeds (laps in 20 of 20 episodes), but zigzags
  across both lanes (|omega| 2.1-3.4 rad/s, |lateral| 10-22 cm); the third seed leaves the
  road in every episode. So the paper's claim holds where leaving the road is cheap; with
  its own -1000 ending we do not see it on embeddings. From raw pixels with the paper's
  settings (3 seeds each, 15,000 steps, 49-66 minutes each) neither reward laps. The lane
  reward stands still in two seeds (0.0 m in 1000 steps) and creeps 1.0 m in the third, never
  leaving the road. The tile penalty gives three behaviours in three seeds, none a lap: seed 0
  creeps 1.7 m; seed 1 drives circles about 0.6 m across (|omega| 1.2 rad/s at 0.7 m/s) over
  the same 3-5 tiles, which the lane metres counted (18.4 m per episode: the lane pose follows
  the heading's direction) and the net lane metres do not (2.5 m; turned back in 20 of 20
  episodes); seed 2 drives onto about 10 new tiles in 14 s
  and then hits an object (70 % of its episodes) or leaves the road (30 %), in every episode:
  the paper's "ending the series of trajectories as soon as possible". So from pixels the
  paper's claim holds in one seed of three, and the tile penalty makes two of three pixel
  agents drive (in circles, or into an object) where the lane reward leaves them standing.

  **Generalisation (never measured in the paper).** Trained on large_loop only, the state and
  encoded agents lap `loop` in every episode and `town` (3-way and 4-way intersections) in
  60-80 % of them. `zigzag` is an open road that ends: the PD expert and the state agents
  drive to its end and off (about 3 m from the seeded starts); two of the three encoded
  agents instead turn around in the lane at the dead end and drive back, which the lap
  counter scores as laps. The plain raw-CNN agent (one seed, 40 % laps at home) does not
  carry over to `loop` (0.6 m) and laps 40 % of `town`. The DrQ raw-CNN agents carry over
  best of all rows: `loop` 100 % and `town` 80 % in 3 of 3 seeds with no episode ending off
  the road, and on `zigzag` they turn around at the dead end (21.7 m per episode, |omega|
  2.1 rad/s), as two encoded agents do.

  **Levers (the ablation table, state recipe, 3 seeds, 6,000 steps).** Two of the recipe's
  choices carry it: the terminal penalty added (-10) instead of -1000 replacing the step
  (with -1000: 0/70/100 % laps, two seeds never reach 90 %) and the speed floor (without it:
  60/100/60 %, 27 % of episodes end off the road). 3-step returns help: every seed laps by
  2,000-3,000 steps (base: 2,000-6,000), 78 % mean lap rate over the curve against 54 %, and
  |lateral| 2.2 cm against 3.3. Frame skip 2 halves the steps to a lap (it also doubles the
  simulated time per step, so the lane metres are not comparable). No help at this budget:
  expert warm-up (the PD expert with noise for the 1,000 warm-up steps: first lap at
  3,000-5,000), LayerNorm + tanh (state inputs are already scaled), a 0.3 -> 0.05 exploration
  decay (same laps, 2.1 cm), an |omega| penalty of 0.1 (smoother, 0.72 rad/s, one seed at
  90 %). Batch 256 with Adam 3e-4 (CleanRL's defaults) hurts: 5/100/40 %. On the encoded
  recipe, 3-step returns keep 100 % laps in 3 of 3 seeds, lower |omega| (0.55-0.57 rad/s)
  and |lateral| to 2.2-3.6 cm (plain: 2.4-4.3), but all three turn around in the 8
  clockwise starts (above), which beta 15 undoes; an autoencoder with an auxiliary lane-pose
  head (weight 0.1) makes the embedding more linear in the lane pose (a ridge probe reads
  lane distance at R^2 0.93 and heading at 0.84, against 0.86 and 0.76 for the plain
  autoencoder) and its agents lap in 3 of 3 seeds, but their |lateral| is not lower (2.5-7.2
  cm). Training the 3-step recipe twice as long (30,000 steps) with best.pt chosen by
  centred metres (`eval.criterion=centred_lane_distance_m`: each lane metre weighted by
  1 - |lateral| / 10 cm) does not lower |lateral| either: the chosen checkpoints drive
  1.7, 3.4 and 5.4 cm from the centre, and two of them end 10-15 % of the 20 protocol
  episodes off the road (laps 90/100/85 %). Five training-time episodes are too few to rank
  checkpoints that all lap by how centred they drive; the seed sets the offset (seed 0 held
  1.6-2.2 cm from 10,000 steps on, seeds 1 and 2 3.0-4.8 cm throughout). LayerNorm + tanh on
  the embedding before the MLPs (`algo.layer_norm=true`, DrQ-v2's trunk; 3-step returns, 15,000
  steps, 3 seeds) does not help either: laps 95/80/100 %, |lateral| 3.3/6.4/2.6 cm, against
  100 % x 3 and 2.2-3.6 cm without it. Each of these 15,000-step runs took about 6 minutes
  (the flushed denormals; the earlier encoded runs took 7-13). Doubling the lane-distance
  weight (beta 6, 3-step returns) keeps 100 % laps in 3 of 3 seeds and lowers |lateral| a
  little, to 2.5/3.1/2.2 cm (beta 3: 2.2-3.6), about 4 minutes per run: closer to 2 cm, not
  under it. Beta 10 (the paper's weight) gives 2.1/2.1/1.5 cm and beta 15 1.8/1.8/1.5 cm, each
  with laps in 20 of 20 episodes in 3 of 3 seeds and |omega| 0.6-0.7 rad/s: the lane-distance
  weight is the lever for centring, and the encoded recipe now has beta 15 with 3-step
  returns. Beta 10 with exploration decaying from 0.3 to 0.05 over the 15,000 steps is as
  good (1.5/1.6/1.8 cm). The lane-pose autoencoder does not add to beta 6 (2.1/3.2/3.1 cm,
  one seed 90 % laps).

  **Domain randomisation (the appearance section).** Trained on clean frames, the encoded
  agents lap 10-40 % of the held-out appearance episodes (100 % clean). Trained with
  randomisation (training ranges, a randomised autoencoder whose probe reads lane distance
  at R^2 0.66 only) for the same 15,000 steps they do worse there, 0-20 %, and lap 80-100 %
  of clean episodes; the DrQ raw-CNN agents, trained clean, lap 30/30/0 % of them. At this
  budget randomisation over these ranges does not buy robustness
  to the held-out set (its camera pose and field of view lie outside training; the
  randomised encoder loses lane information); a longer run or a lane-pose head on the
  randomised encoder are the next things to try.

  **Targets of the learning issue.** State TD3: met (100 % of 20 episodes, 3 of 3 seeds,
  about 3 minutes to the best checkpoint). Encoded TD3: met by the recipe as it now is
  (3-step returns, beta 15): laps in 20 of 20 episodes in 3 of 3 seeds, mean |lateral|
  1.5-1.8 cm, |omega| 0.65-0.70 rad/s, about 4-5 minutes per 15,000-step run after 12.3
  minutes of frame collection (1.8) and pretraining (10.5); also by 3-step returns with beta
  10 and exploration decaying 0.3 -> 0.05 (1.5-1.8 cm). Beta 3, 6 and 10 alone did not
  bring all 3 seeds under 2 cm (2.2-3.6, 2.2-3.1, 1.5-2.1 cm). Raw CNN, >= 80 % laps within 3 hours: met by `+recipe=pixels_drq` in 3 of 3
  seeds (100 % of the 20 episodes each; best checkpoints at 30,000-35,000 steps, 80-115
  minutes of a shared core); not by the plain pixel recipe (40 %). The paper's 300,000
  encoded steps in 60 minutes: met for the training loop on a quiet machine: the paper's DDPG
  preset on embeddings runs 149 env steps/s overlapped (`train.overlap=true`), 300,000 steps
  in 34 minutes (57 sequential), evaluation excluded (scripts/benchmark.py train,
  docs/benchmarks/train.json); its own evaluation cadence (5 episodes every 1,000 steps) adds
  2.5 evaluation steps per training step, so a run with it takes hours. The paper's 300,000
  steps from raw pixels would take about 15 hours of a core here with the DrQ recipe (103
  minutes per 35,000 steps, one update per two env steps) and about 22 hours with the paper's
  settings (66 minutes per 15,000, one update per step). Updates are 92 % of a pixel loop's
  wall clock (47 of 51 s in the train benchmark), so a GPU would shorten it by about what it
  speeds up the update; not measured: no GPU was lent to these sessions. Overlapped collection
  against the sequential loop (scripts/benchmark.py train, 4,000 steps, quiet machine, the
  latest entry of docs/benchmarks/train.json): the encoded TD3 recipe 1.43x with one env
  worker and 1.78x with two (`train.num_envs=2 train.overlap=true`), the paper's encoded DDPG
  1.57x and 1.74x (its 300,000 steps: 40 minutes with two workers, 71 in series), state 1.00x
  (its updates take 15.1 of its 18.6 s: overlap can give it at most 1.11x), pixels 0.93x-1.06x
  (session 4: updates 47 of 51 s). So the 1.6x target is met for encoded runs with two
  workers and cannot be for the state and pixel loops, whose learner is the whole loop. The
  two-worker recipe drives as well as the one in series (its row: laps in 20 of 20 episodes in
  3 of 3 seeds, 1.1-1.5 cm mean |lateral|); its runs took 3.5-3.9 minutes against 4.25 for
  the same recipe in series on the same quiet machine: the training loop about 130 s against
  205, but the evaluations (15,000 rendered steps in a run) still run in series in the
  learner. That in-series run reproduced encoded_n3b15_s0, run two code versions earlier,
  bit for bit (the same return and lane metres at every evaluation).

  **Not done, and why.** The expert warm-up on pixels as a row: its three seeds reached
  30,000 of the 35,000 steps on a third CPU, whose machine was then reset (a first look in
  docs/results/pixel_levers: the first evaluation lapping 5 of 5 at 15,000-20,000 steps, no
  sooner than the recipe's); on the encoded recipe it laps in 20 of 20 episodes in 3 of 3 seeds at less than
  half the lateral error, but later, and two seeds of three turn back in 12 of 20
  (docs/results/avx2), so the recipe keeps its random warm-up. The generalisation and
  appearance tables' net lane metres (their evaluations predate the metric). Five pixel
  levers are not in this report's runs but were run since at its 35,000 steps on a third CPU
  (docs/results/pixel_levers). A frame stack of 3 (`obs.frame_stack=3`) laps in 0 / 100 / 100 %
  of the 20 episodes (the recipe without it: 100 / 100 / 100 %): its first evaluations lapping
  5 of 5 came at 15,000 and 30,000 steps, and seed 0 never drove. LayerNorm (`algo.layer_norm` then acted on vector
  inputs only and was silently ignored for pixels, mended since) laps in 20 of 20 episodes in
  3 of 3 seeds as the recipe does, no sooner, and turns back as often. A pre-tanh penalty
  (`algo.preact_penalty=1.0`) keeps the actor off the tanh's corner and laps in 0 / 60 / 55 %,
  nearly straight off the road in its first evaluations and slower where it laps. The DrQ
  shifts with 1-step returns (`replay.n_step=1`) lap in 100 / 90 / 0 %, the first 5-of-5
  evaluation at 30,000 steps in one seed and never in the others: the 3-step returns are
  needed. The 3-step returns without the shifts (`algo.augment_shift=0`) lap in 100 / 100 / 75 %,
  but one seed turns back in all 20 episodes and one ends 5 of 20 early: the shifts are needed
  too. These
  runs kept best.pt by clean lane metres (the default when they ran), which counts a circle's
  lane metres; for the agents that lap the two differ by at most the metres before a U-turn
  (0.4 of 28.6 m for the DrQ agents). New runs keep it by clean net lane metres, which circles
  cannot game (the default since 2026-12-18: an AVX2 DrQ seed's circles at 15,000 steps, 25.5
  lane metres and 3.8 net, had become its best.pt under the old one).
hydra:
  run:
    dir: outputs/results/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
