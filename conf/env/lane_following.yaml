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
    lens:                     # the camera's lens (driving/sim/lens.py); pinhole is the default
      model: pinhole          # pinhole | radtan (plumb_bob: k1 k2 p1 p2 k3) | equidistant (k1..k4)
      fx: 305.5718893575089   # K and D of gym-duckietown's DB18 calibration, at calib_width x calib_height
      fy: 308.8338858195428
      cx: 303.0797142544728
      cy: 231.8845403702499
      distortion: [-0.2, 0.0305, 0.0005859930422629722, -0.0006697840226199427, 0.0]
      calib_width: 640
      calib_height: 480
      oversample: 1.5         # wide pinhole render pixels per output pixel at the centre
      max_render_factor: 4.0  # the wide render is at most 4x the output per side (a fisheye's rim)
  actuation:                  # between policy and wheels (driving/envs/actuation.py); the ideal model by default
    delay_steps: 0            # env steps before a command drives the wheels
    delay_s: 0.0              # or seconds (rounded to steps; adds to delay_steps)
    gain: 1.0                 # left *= gain - trim, right *= gain + trim
    trim: 0.0
    noise_std: 0.0            # Gaussian noise on each executed wheel command, per step
  movers:                     # a map's static: false duckies walk and duckiebots drive (driving/envs/movers.py)
    enabled: true             # false: they stand (still solid); no shipped map has movers
    duckie_speed: 0.1         # m/s
    duckie_walk_distance: 0.585
    duckie_pause_s: [0.5, 2.0]
    duckiebot_speed: 0.2
    duckiebot_lookahead: 0.1
  optional_objects: false     # a map's `optional: true` objects are skipped unless true
  randomize:                  # domain randomisation (driving/envs/randomization.py); [lo, hi] ranges, null: knob off
    enabled: false            # the master switch: false draws nothing (frames as without randomisation)
    light_azimuth_deg: [0.0, 360.0]     # light direction, per episode (changes shading)
    light_elevation_deg: [35.0, 90.0]
    light_intensity: [0.75, 1.0]        # multiplies every body's colour (pybullet ignores its own)
    light_colour: [0.9, 1.0]            # per-channel factor (white balance)
    ground_tint: [0.85, 1.0]            # per-channel factor on the ground texture (> 1 clips to 1)
    ground_colour_jitter: [-20.0, 20.0] # RGB offset of asphalt, grass, floor, white, yellow, red
    texture_noise_std: [0.0, 8.0]       # world-anchored ground noise, RGB levels
    texture_noise_cells_per_tile: 8
    object_colour: [0.7, 1.3]           # per-channel factor on map objects (EGL only)
    camera_height: [-0.01, 0.01]        # metres added
    camera_tilt_deg: [-3.0, 3.0]
    camera_fov_deg: [-4.0, 4.0]         # pinhole lens only
    camera_forward: [-0.01, 0.01]
    camera_lateral: [-0.01, 0.01]
    exposure: [0.8, 1.25]               # image gain, per episode
    blur_sigma: [0.0, 0.8]              # pixels, per episode
    noise_std: [0.0, 5.0]               # per-step pixel noise std (drawn per episode)
    distractors: 0                      # bodies placed off the road each episode (built once)
    distractor_clearance: 0.15          # metres from any drivable tile
# The held-out appearance set: ranges outside the training ones above, for evaluation only
# (the env ignores this node; it is not under kwargs). Evaluate on it with
#   python scripts/evaluate.py ... 'env.kwargs.randomize=${env.held_out_randomize}'
held_out_randomize:
  enabled: true
  light_azimuth_deg: [0.0, 360.0]
  light_elevation_deg: [15.0, 35.0]     # lower sun than any training draw
  light_intensity: [0.5, 0.75]          # darker
  light_colour: [0.75, 0.9]             # stronger colour cast
  ground_tint: [0.65, 0.85]
  ground_colour_jitter: [-40.0, 40.0]   # wider (contains the training range: colour draws overlap)
  texture_noise_std: [8.0, 14.0]
  texture_noise_cells_per_tile: 8
  object_colour: [0.4, 0.7]
  camera_height: [0.01, 0.02]
  camera_tilt_deg: [3.0, 6.0]
  camera_fov_deg: [4.0, 8.0]
  camera_forward: [0.01, 0.02]
  camera_lateral: [0.01, 0.02]
  exposure: [1.25, 1.5]
  blur_sigma: [0.8, 1.5]
  noise_std: [5.0, 10.0]
  distractors: 6
  distractor_clearance: 0.15
