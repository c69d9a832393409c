# duckdrive/LaneFollowing-v0: camera images of a Duckietown-style lane world.
id: duckdrive/LaneFollowing-v0
max_episode_steps: 500        # the paper's episode limit
kwargs:
  map: large_loop             # a shipped map name (driving/world/maps) or a path to a YAML map
  action_mode: wheels         # wheels (the paper's torques) | velocity_steering
  wheel_low: 0.0              # the paper's torque setting: forward-only wheels in [0, 1]
  wheel_high: 1.0
  max_omega: 6.0              # velocity_steering: yaw rate (rad/s) at steering 1
  frame_skip: 1
  start_lateral: 0.04         # reset: metres of random offset from the right-lane centre
  start_angle_deg: 15.0       # reset: degrees of random heading error
  start_tile: null            # [i, j] to always start on one tile
  start_pose: null            # [x, y, heading_rad] to always start at one pose
  render:
    backend: egl              # egl | tiny (TinyRenderer, CPU)
    fallback: none            # none: fail with a clear message where EGL cannot load | tiny
    px_per_tile: 160
  camera:
    height: 0.108
    forward: 0.066
    tilt_deg: 19.15
    fov_y_deg: 75.0
