# duckdrive/GoalNavigation-v0 as seed 001 (e-puck DDPG) has it: 8 proximity sensors,
# gas and turning (left = gas + turning, right = gas - turning; the seed's "+" for
# both cannot turn), a fixed layout and a fixed start, goal radius 0.1 m, 6000
# steps, 10 observation values (no velocities).
defaults:
  - override /obs@_global_.obs: vector
  - override /reward@_global_.reward: epuck  # seed 001's reward

id: duckdrive/GoalNavigation-v0
max_episode_steps: 6000         # seed 001: reset when steps > 6000
kwargs:
  map: null
  arena_size: [2.0, 2.0]        # rounded up to 4 x 4 tiles (2.34 m)
  walls: true
  wall_thickness: 0.1
  wall_height: 0.25
  obstacles:
    boxes: 2
    cylinders: 2
    box_size: [0.25, 0.25]
    cylinder_diameter: 0.2
    height: 0.25
    gap: 0.35
    margin: 0.2
    randomize: false            # seed 001: the same arena in every episode
    layout_seed: 1
  sensor:
    preset: epuck8              # the e-puck's 8 infra-red sensors (Webots orientations)
    max_range: 0.5
    rays_per_sector: 1
    noise_std: 0.01
  action_mode: gas_turning
  dt: 0.064                     # two of Webots' default 32 ms steps
  goal_radius: 0.1              # seed 001: "distance from target < 0.1 units"
  collision_distance: null      # the footprint decides (the e-puck seed resets on hitting a wall)
  goal_distance: [0.3, 2.5]
  curriculum_steps: 0
  curriculum_start: 1.0
  start_pose: [0.35, 0.35, 3.93]  # seed 001: the same start every episode (a corner, facing away)
  goal: null
  start_clearance: 0.2
  goal_clearance: 0.2
  include_velocity: false       # seed 001's 10 values
  normalize_obs: true
  camera: false
  max_steps: ${..max_episode_steps}  # the limit StepState reports (TimeLimit truncates)
  robot:
    max_wheel_speed: 0.25       # m/s at wheel command 1 (the e-puck's is 0.13)
