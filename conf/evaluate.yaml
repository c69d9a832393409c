# python scripts/evaluate.py run=RUN_DIR                      # a trained run (best.pt, else latest.pt)
# python scripts/evaluate.py run=RUN_DIR map=town episodes=20  # generalisation to another map
# python scripts/evaluate.py policy=expert                    # the PD lane follower on env below
# python scripts/evaluate.py policy=greedy env=goal_navigation  # navigation baselines: greedy, random
# One episode loop and one schema for every env (driving/training/metrics.py).
# env comes after the groups an env config overrides (obs, reward), as in train.yaml.
defaults:
  - obs: pixels
  - reward: lane
  - env: lane_following
  - _self_

run: null            # a run folder or checkpoint file (its own env/obs/reward config is used)
checkpoint: best.pt  # which checkpoint of a run folder (latest.pt where it has no best.pt)
policy: agent        # agent (needs run) | expert (PD lane follower) | greedy (goal seeker) | random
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
hydra:
  run:
    dir: ${out}
  job:
    chdir: false
