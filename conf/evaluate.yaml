# python scripts/evaluate.py run=RUN_DIR                      # a trained run (best.pt, else latest.pt)
# python scripts/evaluate.py run=RUN_DIR map=town episodes=20  # generalisation to another map
# python scripts/evaluate.py policy=expert                    # the PD lane follower on env below
# python scripts/evaluate.py policy=greedy env=goal_navigation  # navigation baselines: greedy, random
# python scripts/evaluate.py suite=heldout 'runs=[RUN1,RUN2]' out=DIR  # the held-out suite (suites below)
# One episode loop and one schema for every env (driving/training/metrics.py).
# env comes after the groups an env config overrides (obs, reward), as in train.yaml.
defaults:
  - obs: pixels
  - reward: lane
  - env: lane_following
  - _self_

run: null            # a run folder or checkpoint file (its own env/obs/reward config is used)
checkpoint: best.pt  # which checkpoint of a run folder (latest.pt where it has no best.pt)
policy: agent        # agent (needs run) | expert (PD lane follower) | straight (both wheels at the
                     # expert's speed) | greedy (goal seeker) | random
episodes: 20
seed: 1000000        # starts: lane poses / navigation scenarios drawn from this seed, the same for every policy
map: null            # evaluate on another map than the run trained on
env_kwargs: {}       # env kwargs over the run's own, e.g. '+env_kwargs.randomize=${env.held_out_randomize}'
max_episode_steps: 1000  # lane: 33 s, room for a lap of large_loop from any start; null: the run's own limit
num_threads: 1       # torch threads (one: see driving/commands/__init__.py); null: every core
video_episodes: 1    # mp4s of the first episodes, in videos/
name: null           # the row's name in eval.md (default: the policy, or the run folder)
out: outputs/evaluate/${now:%Y-%m-%d_%H-%M-%S}
expert:
  _target_: driving.experts.LaneFollowingController
  speed: 0.5
# The held-out suite (driving/analysis/suite.py, SuiteSpec's fields): suite=heldout evaluates
# `runs` (a list: seeds of one agent, named by `name`; or {name: [runs]}) and the baselines
# over it, aggregated as interquartile means with stratified-bootstrap intervals.
suite: null          # null: evaluate one run or policy as above; heldout: the suite below
runs: null           # the suite's run folders
suites:
  heldout:
    episodes: 10             # seeded episodes per condition and run
    seed: 1000000            # their starts, the same for every run and baseline
    max_episode_steps: 1000  # 33 s: a lap of the largest generated map from any start
    train_map: true          # each run's own env
    test_maps: 20            # test-split generated maps (disjoint from train by seed and road shape)
    test_maps_seed: 0        # draws their seeds: the suite's maps are fixed by it
    shipped_maps: true       # the shipped maps no run trained on
    appearance: ${env.held_out_randomize}
    actuation:               # each replaces the run's env.actuation (its look stays)
      delay_0.1s: {delay_s: 0.1}
      trim_+0.05: {trim: 0.05}
      trim_-0.05: {trim: -0.05}
      gain_x1.1: {gain: 1.1}
      gain_x0.9: {gain: 0.9}
    appearance_knobs: false  # true: each held-out knob alone as a diagnostic row (not in the overall)
    camera:                  # camera jitter alone: the held-out set's camera ranges, no other knob
      enabled: true
      light_azimuth_deg: null
      light_elevation_deg: null
      light_intensity: null
      light_colour: null
      ground_tint: null
      ground_colour_jitter: null
      texture_noise_std: null
      object_colour: null
      camera_height: ${env.held_out_randomize.camera_height}
      camera_tilt_deg: ${env.held_out_randomize.camera_tilt_deg}
      camera_fov_deg: ${env.held_out_randomize.camera_fov_deg}
      camera_forward: ${env.held_out_randomize.camera_forward}
      camera_lateral: ${env.held_out_randomize.camera_lateral}
      exposure: null
      blur_sigma: null
      noise_std: null
    score: success           # the summary key that scores a run on a condition
    reps: 50000              # bootstrap replicates of an interval (rliable's default)
    profile_reps: 2000       # ... of the performance profile's band
    bootstrap_seed: 0
    baselines: [expert, straight, random]
    baseline_speed: 0.5      # expert and straight: one speed, so the two differ by the steering alone
hydra:
  run:
    dir: ${out}
  job:
    chdir: false
