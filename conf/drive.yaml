# Drive the lane world with the scripted PD controller and write an mp4 of the drive plus a
# PNG of what the camera sees.
defaults:
  - env: lane_following
  - obs: pixels
  - _self_

seed: 0
map: null            # a shipped map name or a path (shorthand for env.kwargs.map); null: the env's
steps: 300
controller:
  _target_: driving.experts.LaneFollowingController
  speed: 0.5
video_fps: 30
hydra:
  run:
    dir: outputs/drive/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
