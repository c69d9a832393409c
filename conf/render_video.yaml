# python scripts/render_video.py checkpoint=/abs/run/checkpoints/latest.pt
# python scripts/render_video.py checkpoint=controller       # the scripted PD expert
# env comes after the groups an env config overrides (obs, reward), as in train.yaml.
defaults:
  - obs: pixels
  - reward: lane
  - env: lane_following
  - _self_

checkpoint: ???      # a training checkpoint (its env/obs/reward config is used), or "controller"
episodes: 3
seed: 1000000        # start poses: the evaluator's fixed, seeded poses (as scripts/evaluate.py)
map: null            # override the map the checkpoint was trained on
out: outputs/videos/${now:%Y-%m-%d_%H-%M-%S}
fps: 30
num_threads: 1       # torch threads (one: see driving/commands/__init__.py); null: every core
gif: true            # also a GIF of the first episode (for READMEs): camera | top-down | overlay
gif_frames: 100      # at gif_every 3: 300 steps, 10 s of driving (about 2.5 MB at scale 1)
gif_scale: 1.0       # 592 px wide at 1.0: the overlay stays readable
gif_every: 3         # every third env step
controller:
  _target_: driving.experts.LaneFollowingController
  speed: 0.5
hydra:
  run:
    dir: ${out}
  job:
    chdir: false
