"""GoalNavigationEnv: drive a differential-drive robot to a goal among obstacles, by range sensors.

The two navigation seeds in one env:

- seed 000 (TD3, laser): `sensor.preset=laser20`, `action_mode=velocity`
  (v = (a0 + 1) / 2 * max_linear_speed, omega = a1 * max_angular_speed),
  obstacles re-placed every episode ("the environment changes with every
  test"), goal radius 0.3 m, 500 steps, 24 observation values.
- seed 001 (DDPG, e-puck): `sensor.preset=epuck8`, `action_mode=gas_turning`,
  a fixed layout (`obstacles.randomize=false`, or the map's objects) and a
  fixed `start_pose`, goal radius 0.1 m, 6000 steps, 10 values
  (`include_velocity=false`). The seed prints "Left = Gas + Turning, Right =
  Gas + Turning", which cannot turn; we use left = gas + turning, right = gas -
  turning, so a positive turning command turns clockwise (to the right).

The arena is a map's extent (a floor-only map of `arena_size` by default,
rounded up to whole tiles) with walls around it, the map's collidable objects
as fixed boxes, and `obstacles.boxes` boxes and `obstacles.cylinders` cylinders.
The goal is sampled in free space at a distance from the start in
`goal_distance`; with `curriculum_steps` > 0 the upper end grows linearly from
`curriculum_start` to `goal_distance[1]` over that many steps of this env (each
env of a vector env counts its own; a resumed training run continues the count,
`restore_step_count`).

Observation (float32): the sensor readings, goal distance, goal angle relative
to the heading (counter-clockwise positive), and, with `include_velocity`, the
last v and omega. With `normalize_obs` (default) they are scaled to about
[-1, 1]: ranges / max_range, distance / arena diagonal, angle / pi,
v / max speed, omega / max yaw rate; without, they are metres, radians, m/s and
rad/s as the seeds feed them. `camera=true` makes it a Dict {"state", "image"}
with the forward camera (a Scene of the map).

`terminated` on reaching the goal (distance < goal_radius) or on a collision:
the robot footprint overlaps a solid, or (seed-style) the nearest noise-free
range reading is below `collision_distance`. `truncated` comes from the
registration's TimeLimit. The env defines no reward: it hands a StepState to
the reward it is given (default `rewards.goal.goal_reward()`).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from typing import Any

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from driving.envs.arena import (
    ObstacleParams,
    floor_map,
    place_obstacles,
    sample_goal,
    sample_start,
    wall_solids,
)
from driving.envs.params import checked_action, params_from
from driving.sim.collision import footprint_hits
from driving.sim.robot import (
    RobotParams,
    RobotState,
    footprint_corners,
    integrate,
    wheel_velocities,
)
from driving.sim.sensors import RangeSensor, RayWorld, Solid, make_sensor_spec
from driving.sim.topdown import TopDown
from driving.world.map import Map, load_map
from rewards.registry import make_reward
from rewards.state import StepState

ACTION_MODES = ("velocity", "gas_turning")
MAX_LINEAR_SPEED, MAX_ANGULAR_SPEED = 0.5, 1.0
"""action_mode=velocity's top speeds by default (m/s, rad/s: seed 000's)."""
SOLID_COLOURS = {"wall": (90, 90, 95), "box": (165, 105, 55), "cylinder": (50, 115, 205)}


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


class GoalNavigationEnv(gym.Env):
    """Reach a goal in a cluttered arena from range sensors, goal distance and bearing."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        map: str | Map | None = None,  # noqa: A002 - the field's name in configs
        map_strict: bool = False,
        arena_size: tuple[float, float] = (4.0, 4.0),
        walls: bool = True,
        wall_thickness: float = 0.1,
        wall_height: float = 0.25,
        obstacles: Mapping | None = None,
        sensor: Mapping | None = None,
        action_mode: str = "velocity",
        max_linear_speed: float = MAX_LINEAR_SPEED,
        max_angular_speed: float = MAX_ANGULAR_SPEED,
        dt: float = 0.1,
        goal_radius: float = 0.3,
        collision_distance: float | None = 0.15,
        goal_distance: tuple[float, float] = (0.5, 3.5),
        curriculum_steps: int = 0,
        curriculum_start: float = 1.0,
        start_pose: tuple[float, float, float] | None = None,
        goal: tuple[float, float] | None = None,
        start_clearance: float = 0.3,
        goal_clearance: float = 0.25,
        include_velocity: bool = True,
        normalize_obs: bool = True,
        camera: bool = False,
        obs_height: int = 120,
        obs_width: int = 160,
        render: Mapping | None = None,
        camera_params: Mapping | None = None,
        robot: Mapping | None = None,
        reward: Any = None,
        reward_kwargs: dict | None = None,
        max_steps: int = 500,
        render_mode: str | None = None,
    ):
        """Long for a reason: gym.make passes the env's config as flat keyword arguments (the
        36-line signature, each documented in conf/env/goal_navigation.yaml); the body only
        checks and stores them, building the arena and ray world through arena.py and sim/."""
        super().__init__()
        lo, hi = self._check_arguments(action_mode, render_mode, goal_radius, dt, goal_distance)
        self.map = (map if isinstance(map, Map) else load_map(map, strict=map_strict) if map is not None
                    else floor_map(*arena_size))
        self.extent = self.map.extent
        self.obstacle_params = params_from(ObstacleParams, obstacles, "env.obstacles")
        self.sensor = RangeSensor(make_sensor_spec(**dict(sensor or {})))
        self.robot = params_from(RobotParams, robot, "env.robot")
        self.action_mode = action_mode
        self.max_linear_speed, self.max_angular_speed = float(max_linear_speed), float(max_angular_speed)
        if action_mode == "gas_turning" and (self.max_linear_speed, self.max_angular_speed) != (
                MAX_LINEAR_SPEED, MAX_ANGULAR_SPEED):
            raise ValueError(
                "env.max_linear_speed / max_angular_speed apply to action_mode=velocity; gas_turning "
                "commands the wheels, whose top speed is env.robot.max_wheel_speed: set that instead")
        self.dt = float(dt)
        self.goal_radius = float(goal_radius)
        self.collision_distance = None if collision_distance is None else float(collision_distance)
        self.goal_distance = (lo, hi)
        self.curriculum_steps, self.curriculum_start = int(curriculum_steps), float(curriculum_start)
        self.start_pose = None if start_pose is None else tuple(float(v) for v in start_pose)
        self.fixed_goal = None if goal is None else tuple(float(v) for v in goal)
        self._check_inside(("goal", self.fixed_goal), ("start_pose", self.start_pose))
        self.start_clearance, self.goal_clearance = float(start_clearance), float(goal_clearance)
        self.include_velocity, self.normalize_obs = bool(include_velocity), bool(normalize_obs)
        self.render_mode = render_mode
        # What StepState reports; the TimeLimit wrapper (max_episode_steps) does the truncating.
        self.max_steps = int(max_steps)
        self.reward = make_reward(reward, reward_kwargs, default="goal", world="goal")
        self._check_reward_limits()

        w, h = self.extent
        self.wall_solids = wall_solids(self.extent, wall_thickness, wall_height) if walls else ()
        self.map_solids = tuple(Solid("box", o.x, o.y, o.heading, *o.footprint, max(o.height, 0.1))
                                for o in self.map.objects if o.collidable and o.static)
        self.diagonal = math.hypot(w, h)

        self.camera = bool(camera)
        self._build_world(render, camera_params, obs_width, obs_height)

        self._build_spaces(obs_height, obs_width)
        self._fixed_obstacles: tuple[Solid, ...] | None = None
        if not self.obstacle_params.randomize:
            self._fixed_obstacles = self._place_obstacles(
                np.random.default_rng(self.obstacle_params.layout_seed), self.start_pose,
                self.fixed_goal)
        self.obstacles: tuple[Solid, ...] = ()
        self.solids: tuple[Solid, ...] = ()
        self.state = RobotState()
        self.goal = (0.0, 0.0)
        self.total_steps = 0
        self._curriculum_fraction: float | None = None
        self._steps = 0
        self._path_length = 0.0
        self._start_goal_distance = 0.0
        self._trajectory: list[tuple[float, float]] = []
        self._ranges = np.full(self.sensor.num_sectors, self.sensor.max_range)
        self._last: StepState | None = None

    def _check_reward_limits(self) -> None:
        """A reward's own goal radius and step limit (the e-puck table's) against the env's."""
        target = getattr(self.reward, "target_radius", None)
        if target is not None and target < self.goal_radius:
            raise ValueError(
                f"reward.target_radius={target} is inside env.kwargs.goal_radius={self.goal_radius}: "
                "the episode ends on reaching the goal radius before the target reward is paid; "
                "make them equal (env=goal_navigation_epuck: both 0.1)")
        limit = getattr(self.reward, "step_limit", None)
        if limit is not None and limit > self.max_steps:
            logging.getLogger(__name__).warning(
                "reward.step_limit=%d is beyond the episode limit (%d steps): its timeout row never "
                "fires and its time penalty stays below %.2f per step; set reward.step_limit to "
                "the env's max_episode_steps", limit, self.max_steps, self.max_steps / limit)

    def _check_arguments(self, action_mode, render_mode, goal_radius, dt, goal_distance
                         ) -> tuple[float, float]:
        """Bad arguments fail here, naming the field; returns the goal distance range."""
        if action_mode not in ACTION_MODES:
            raise ValueError(f"env.action_mode: {action_mode!r} is not one of {ACTION_MODES}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: {render_mode!r} not in {self.metadata['render_modes']}")
        if not (math.isfinite(goal_radius) and goal_radius > 0):
            raise ValueError(f"env.goal_radius: must be > 0 metres, got {goal_radius}")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"env.dt: must be a positive number of seconds, got {dt}")
        lo, hi = (float(v) for v in goal_distance)
        if not 0 <= lo <= hi:
            raise ValueError(f"env.goal_distance: need 0 <= min <= max, got {goal_distance}")
        return lo, hi

    def _check_inside(self, *points) -> None:
        w, h = self.extent
        for name, point in points:
            if point is not None and not (0 <= point[0] <= w and 0 <= point[1] <= h):
                raise ValueError(f"env.{name}: {list(point)} lies outside the {w:.2f} x {h:.2f} m arena")

    def _build_world(self, render, camera_params, obs_width: int, obs_height: int) -> None:
        """The ray world, and with camera=true the scene it joins (its solids show in that camera)."""
        self.scene = None
        if not self.camera:
            self.world = RayWorld()
            return
        from driving.sim.camera import CameraParams
        from driving.sim.scene import RenderParams, Scene

        self.scene = Scene(self.map, params_from(RenderParams, render, "env.render"),
                           params_from(CameraParams, camera_params, "env.camera_params"),
                           obs_width, obs_height)
        self.world = RayWorld(self.scene.client, self.scene.offset)

    # -- spaces -------------------------------------------------------------------------------
    def _build_spaces(self, obs_height: int, obs_width: int) -> None:
        n, r = self.sensor.num_sectors, self.sensor.max_range
        v_max = self._v_max()
        v_lo = -v_max if self.action_mode == "gas_turning" else 0.0
        w_max = self._omega_max()
        if self.normalize_obs:
            low = [0.0] * n + [0.0, -1.0] + ([v_lo / v_max, -1.0] if self.include_velocity else [])
            high = [1.0] * (n + 1) + [1.0] + ([1.0, 1.0] if self.include_velocity else [])
        else:
            low = [0.0] * n + [0.0, -math.pi] + ([v_lo, -w_max] if self.include_velocity else [])
            high = [r] * n + [self.diagonal, math.pi] + ([v_max, w_max] if self.include_velocity else [])
        state_space = spaces.Box(np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32)
        if self.camera:
            self.observation_space = spaces.Dict({
                "state": state_space,
                "image": spaces.Box(0, 255, (obs_height, obs_width, 3), np.uint8)})
        else:
            self.observation_space = state_space
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def _v_max(self) -> float:
        return self.robot.max_wheel_speed if self.action_mode == "gas_turning" else self.max_linear_speed

    def _omega_max(self) -> float:
        if self.action_mode == "gas_turning":
            return 2 * self.robot.max_wheel_speed / self.robot.wheel_baseline
        return self.max_angular_speed

    # -- layout -------------------------------------------------------------------------------
    def _place_obstacles(self, rng: np.random.Generator, start=None, goal=None
                         ) -> tuple[Solid, ...]:
        """Obstacles apart from each other, the walls, the map's objects and a fixed start / goal."""
        keep_out = [(s.x, s.y, s.radius) for s in self.map_solids]
        if start is not None:
            keep_out.append((start[0], start[1], self.start_clearance))
        if goal is not None:
            keep_out.append((goal[0], goal[1], self.goal_clearance))
        return place_obstacles(rng, self.obstacle_params, self.extent, keep_out)

    def goal_distance_range(self) -> tuple[float, float]:
        """The goal distance range of the next reset (the curriculum's current stage)."""
        lo, hi = self.goal_distance
        if self.curriculum_steps <= 0 and self._curriculum_fraction is None:
            return lo, hi
        frac = (self._curriculum_fraction if self._curriculum_fraction is not None
                else min(1.0, self.total_steps / self.curriculum_steps))
        top = min(hi, self.curriculum_start) + (hi - min(hi, self.curriculum_start)) * frac
        return min(lo, top), top

    def restore_step_count(self, steps: int) -> None:
        """Continue the env's own step count (and so its own curriculum, `curriculum_steps`)
        from `steps`: a resumed run's fresh env would start it at 0 again."""
        if int(steps) < 0:
            raise ValueError(f"restore_step_count: steps must be >= 0, got {steps}")
        self.total_steps = int(steps)

    def set_curriculum_progress(self, fraction: float | None) -> None:
        """Drive the curriculum from outside (a trainer's progress in [0, 1]); None: own steps."""
        self._curriculum_fraction = None if fraction is None else min(1.0, max(0.0, float(fraction)))

    # -- gym API --------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        rng = self.np_random
        lo, hi = options.get("goal_distance") or self.goal_distance_range()
        fixed_start = options.get("start_pose") or self.start_pose
        fixed_goal = options.get("goal") or self.fixed_goal
        for _ in range(50):
            self.obstacles = (self._fixed_obstacles if self._fixed_obstacles is not None
                              else self._place_obstacles(rng, fixed_start, fixed_goal))
            self.solids = self.wall_solids + self.map_solids + self.obstacles
            start = (tuple(float(v) for v in fixed_start) if fixed_start
                     else sample_start(rng, self.extent, self.solids, self.start_clearance))
            if start is None:
                continue
            goal = (tuple(float(v) for v in fixed_goal) if fixed_goal
                    else sample_goal(rng, start, lo, hi, self.extent, self.solids, self.goal_clearance))
            if goal is not None:
                break
        else:
            raise RuntimeError(f"env: found no free start and goal {lo:.2f}..{hi:.2f} m apart "
                               "in 50 layouts; lower the obstacle count or the goal distance")
        self.world.set_solids(self.solids, ["wall"] * len(self.wall_solids) + ["box"] * len(
            self.map_solids) + [s.kind for s in self.obstacles])
        if self.camera:
            self.world.move_marker(*goal, radius=min(self.goal_radius, 0.15))
        self.state = RobotState(*start)
        self.goal = goal
        self._steps = 0
        self._path_length = 0.0
        self._trajectory = [(start[0], start[1])]
        self.reward.reset()
        distance, angle = self._goal_polar()
        self._start_goal_distance = distance
        true_ranges = self.world.cast(self.sensor, *start)
        self._ranges = self.sensor.add_noise(true_ranges, rng)
        self._last = self._make_state(true_ranges, (0.0, 0.0), (), distance, distance, angle,
                                      False, False)
        return self._observe(), self._info(self._last, {})

    def goal_polar(self) -> tuple[float, float]:
        """(distance, angle) of the goal from the robot: what the greedy expert steers by."""
        return self._goal_polar()

    def _goal_polar(self) -> tuple[float, float]:
        s = self.state
        dx, dy = self.goal[0] - s.x, self.goal[1] - s.y
        return math.hypot(dx, dy), _wrap(math.atan2(dy, dx) - s.heading)

    def _command(self, action: np.ndarray) -> tuple[float, float, tuple[float, float]]:
        """(v, omega, wheel commands) of an action."""
        r = self.robot
        if self.action_mode == "gas_turning":
            left = float(np.clip(action[0] + action[1], -1.0, 1.0))
            right = float(np.clip(action[0] - action[1], -1.0, 1.0))
            v, omega = wheel_velocities(left, right, r)
            return v, omega, (left, right)
        v = (float(action[0]) + 1.0) / 2.0 * self.max_linear_speed
        omega = float(action[1]) * self.max_angular_speed
        half = 0.5 * omega * r.wheel_baseline
        return v, omega, ((v - half) / r.max_wheel_speed, (v + half) / r.max_wheel_speed)

    def footprint_collides(self, x: float, y: float, heading: float) -> bool:
        """The robot's footprint at this pose overlaps a solid."""
        r = self.robot
        robot = np.array(footprint_corners(x, y, heading, r.length, r.width, r.footprint_offset))
        reach = 0.5 * math.hypot(r.length, r.width) + abs(r.footprint_offset)
        return footprint_hits(robot, x, y, reach, self.solids,
                              lambda s: footprint_corners(s.x, s.y, s.heading, s.length, s.width))

    def step(self, action):
        action = checked_action(action, -1.0, 1.0)
        v, omega, wheels = self._command(action)
        prev_distance = self._last.goal_distance if self._last is not None else 0.0
        x0, y0 = self.state.x, self.state.y
        self.state = integrate(self.state, v, omega, self.dt)
        s = self.state
        self._steps += 1
        self.total_steps += 1
        self._path_length += math.hypot(s.x - x0, s.y - y0)
        self._trajectory.append((s.x, s.y))
        true_ranges = self.world.cast(self.sensor, s.x, s.y, s.heading)
        self._ranges = self.sensor.add_noise(true_ranges, self.np_random)
        collided = self.footprint_collides(s.x, s.y, s.heading) or (
            self.collision_distance is not None and float(true_ranges.min()) < self.collision_distance)
        distance, angle = self._goal_polar()
        reached = distance < self.goal_radius
        state = self._make_state(true_ranges, wheels, tuple(float(a) for a in action), distance,
                                 prev_distance, angle, reached, collided)
        total, terms = self.reward.compute(state)
        self._last = state
        return self._observe(), float(total), bool(reached or collided), False, self._info(state, terms)

    def _make_state(self, ranges: np.ndarray, wheels, action, distance: float, prev_distance: float,
                    angle: float, reached: bool, collided: bool) -> StepState:
        s = self.state
        return StepState(step=self._steps, dt=self.dt, x=s.x, y=s.y, heading=s.heading, v=s.v,
                         omega=s.omega, wheels=tuple(wheels), action=action, collided=collided,
                         goal_distance=distance, prev_goal_distance=prev_distance,
                         goal_angle=angle, reached_goal=reached,
                         ranges=tuple(float(r) for r in ranges), max_range=self.sensor.max_range,
                         max_steps=self.max_steps)

    def _info(self, state: StepState, terms: dict) -> dict:
        return {
            "x": state.x, "y": state.y, "heading": state.heading, "v": state.v,
            "omega": state.omega, "goal_distance": state.goal_distance,
            "goal_angle": state.goal_angle, "reached_goal": state.reached_goal,
            "collided": state.collided, "is_success": state.reached_goal,
            "min_range": min(state.ranges) if state.ranges else math.inf,
            "path_length": self._path_length, "start_goal_distance": self._start_goal_distance,
            "reward_terms": dict(terms),
        }

    def state_vector(self) -> np.ndarray:
        """The observation's float32 vector: readings, goal distance, goal angle[, v, omega]."""
        distance, angle = self._goal_polar()
        s = self.state
        if self.normalize_obs:
            values = [*(self._ranges / self.sensor.max_range), min(distance / self.diagonal, 1.0),
                      angle / math.pi]
            if self.include_velocity:
                values += [s.v / self._v_max(), s.omega / self._omega_max()]
        else:
            values = [*self._ranges, distance, angle]
            if self.include_velocity:
                values += [s.v, s.omega]
        return np.asarray(values, dtype=np.float32)

    def _observe(self):
        vector = self.state_vector()
        if not self.camera:
            return vector
        s = self.state
        return {"state": vector, "image": self.scene.render_camera(s.x, s.y, s.heading)}

    @property
    def ranges(self) -> np.ndarray:
        """The latest readings as the robot sees them (with noise), metres."""
        return self._ranges.copy()

    # -- rendering ------------------------------------------------------------------------------
    def topdown(self, size: int = 320) -> np.ndarray:
        """Top-down RGB drawing: arena, obstacles, rays, goal, trajectory and robot; size rows."""
        w, h = self.extent
        pad = 0.15
        scale = (size // 2 * 2) / (h + 2 * pad)
        width = int(round((w + 2 * pad) * scale)) // 2 * 2
        draw = TopDown(np.full((size // 2 * 2, width, 3), 235, np.uint8), -pad, h + pad, scale)
        for k, solid in enumerate(self.solids):
            colour = SOLID_COLOURS["wall" if k < len(self.wall_solids) else solid.kind]
            if solid.kind == "cylinder":
                draw.circle((solid.x, solid.y), solid.length / 2, colour)
            else:
                draw.polygon(footprint_corners(solid.x, solid.y, solid.heading, solid.length,
                                               solid.width), colour)
        draw.circle(self.goal, self.goal_radius, (30, 170, 60), thickness=1, min_px=2)
        draw.circle(self.goal, 0.0, (30, 170, 60), min_px=3)
        s = self.state
        starts, ends = self.sensor.hit_points(s.x, s.y, s.heading, self._ranges)
        for a, b, r in zip(starts, ends, self._ranges, strict=True):
            draw.line(a, b, (220, 60, 60) if r < self.sensor.max_range - 1e-6 else (250, 170, 170))
        draw.polyline(self._trajectory, (200, 50, 200))
        r = self.robot
        draw.robot(footprint_corners(s.x, s.y, s.heading, r.length, r.width, r.footprint_offset),
                   s.x, s.y, s.heading, (30, 60, 160), 0.15)
        return draw.image

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        top = self.topdown(320)
        if not self.camera:
            return top
        cam = self.scene.render_camera(self.state.x, self.state.y, self.state.heading)
        cam = cv2.resize(cam, (int(round(cam.shape[1] * 320 / cam.shape[0])) // 2 * 2, 320),
                         interpolation=cv2.INTER_NEAREST)
        return np.ascontiguousarray(np.concatenate([cam, top], axis=1))

    def close(self):
        if getattr(self, "world", None) is not None:
            self.world.close()
            self.world = None
        if getattr(self, "scene", None) is not None:
            self.scene.close()
            self.scene = None
