# duckdrive/GoalNavigation-v0 as seed 000 (TD3 laser navigation) has it: laser20,
# (v, omega) actions, a cluttered arena re-drawn every episode, goal radius 0.3 m,
# 500 steps, 24 observation values.
defaults:
  # Networks follow the observation space (a 1-D vector: MLPs).
  - override /obs@_global_.obs: vector
  - override /reward@_global_.reward: goal   # seed 000's reward; a lane reward has no lane here

id: duckdrive/GoalNavigation-v0
max_episode_steps: 500          # seed 000's episode limit
kwargs:
  map: null                     # null: a floor-only arena of arena_size; or a map name / path
  arena_size: [4.0, 4.0]        # metres, rounded up to whole 0.585 m tiles (4.1 x 4.1)
  walls: true
  wall_thickness: 0.1
  wall_height: 0.25
  obstacles:
    boxes: 3
    cylinders: 3
    box_size: [0.3, 0.3]        # length, width (m)
    cylinder_diameter: 0.25
    height: 0.25
    gap: 0.4                    # least free space between two obstacles (m)
    margin: 0.25                # least free space between an obstacle and the walls (m)
    randomize: true             # re-place every episode; false: one layout from layout_seed
    layout_seed: 0
  sensor:
    preset: laser20             # laser20 (20 x 9 degree sectors, front 180) | epuck8
    max_range: 3.0              # metres
    rays_per_sector: 5          # each sector reads the minimum of this many rays
    noise_std: 0.0              # metres of Gaussian noise on each reading
  action_mode: velocity         # velocity: v = (a0 + 1) / 2 * max_linear_speed, omega = a1 * max_angular_speed
  max_linear_speed: 0.5         # m/s (seed 000)
  max_angular_speed: 1.0        # rad/s (seed 000)
  dt: 0.1                       # seconds per step (seed 000's TIME_DELTA)
  goal_radius: 0.3              # metres (seed 000's GOAL_REACHED_DIST)
  collision_distance: 0.15      # nearest range reading (from the axle) below this ends the episode; null: footprint only
  goal_distance: [0.5, 3.5]     # goal sampled this far from the start (m)
  curriculum_steps: 0           # >0: the upper goal distance grows from curriculum_start over this many env steps
                                # (the env's own count, continued by a train.resume; the eval env counts its own;
                                # a training run wants train.curriculum, driven by the run's step, as nav_td3 has)
  curriculum_start: 1.0
  start_pose: null              # [x, y, heading_rad] for a fixed start
  goal: null                    # [x, y] for a fixed goal
  start_clearance: 0.3          # free space around a sampled start (m)
  goal_clearance: 0.25          # free space around a sampled goal (m)
  include_velocity: true        # append the last v and omega (seed 000: 24 values)
  normalize_obs: true           # scale readings, distance, angle, v, omega to about [-1, 1]
  camera: false                 # true: Dict observation {state, image} with the forward camera
  max_steps: ${..max_episode_steps}  # the limit StepState reports (TimeLimit truncates)
