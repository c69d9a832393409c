"""LaneFollowingEnv: camera images of a tiled lane world from a differential-drive robot.

The env owns the world (map, lane geometry, robot, camera, collisions) and
hands a StepState to a reward object it is given; it defines no reward itself.
`terminated` on collision (with a standing or a moving object) or leaving the
road; `truncated` comes from the registration's TimeLimit (500 steps).

Sim-to-real knobs, each off (or ideal) by default: `randomize` (domain
randomisation, envs/randomization.py), `camera.lens` (a distorting lens,
sim/lens.py), `actuation` (delay, trim, gain, noise, envs/actuation.py);
`movers` makes a map's `static: false` duckies and duckiebots move
(envs/movers.py), and `optional_objects` keeps the objects a map marks optional.

Maps per episode: `map` is one map (a shipped name, a generated name such as
"train:42", a path or a Map), a list of them, or a generator spec such as
{split: train, size: [6, 8]} (driving/world/generate.py's MapSpec); each reset
draws its map from the env's seeded np_random before anything else, and
reset(options={"map": ...}) names one. The scene is laid out for the new map in
place (Scene.load_map), so memory stays flat however many maps an env shows.
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import fields, replace
from typing import Any

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from driving.envs.actuation import ActuationParams, Actuator
from driving.envs.movers import MoverParams, Movers
from driving.envs.params import MapSource, checked_action, load_episode_map, params_from
from driving.envs.randomization import ImageKnobs, RandomizeParams, draw_appearance
from driving.sim.camera import CameraParams
from driving.sim.collision import boxes_overlap, proximity_penalty
from driving.sim.lens import Lens, LensParams
from driving.sim.robot import (
    RobotParams,
    RobotState,
    footprint_corners,
    integrate,
    wheel_velocities,
)
from driving.sim.scene import RenderParams, Scene
from driving.sim.topdown import TopDown
from driving.world.lanes import DirectionOfTravel, LaneGeometry, LanePose
from driving.world.map import Map
from rewards.registry import make_reward
from rewards.state import StepState

ACTION_MODES = ("wheels", "velocity_steering")
OBSERVATIONS = ("pixels", "state")
LOOKAHEAD_M = (0.1, 0.25, 0.5)
"""Distances ahead along the lane at which the state observation reads the curvature."""
STATE_FIELDS = ("lane_dist", "lane_angle", "on_lane", *(f"curvature_{d:g}m" for d in LOOKAHEAD_M),
                "v", "omega", "prev_action_0", "prev_action_1")
"""The privileged state observation (observation="state"), in this order."""
NAVIGATION_ONLY = ("goal_distance", "prev_goal_distance", "goal_angle", "reached_goal", "ranges",
                   "max_range")
LANE_INFO = tuple(f.name for f in fields(StepState) if f.name not in NAVIGATION_ONLY)
"""The StepState fields the lane world's info carries (the navigation fields do not apply)."""
SAFETY_RAD_MULT = 1.8  # gym-duckietown's safety-circle multiplier
DEFAULT_REWARD = "driving"
"""The reward when none is given: the recipe's (rewards.progress.driving_reward)."""
MAX_OBS_SIDE = 2048
"""Largest observation side in pixels (the native camera is 640 x 480)."""
WHEEL_RANGE = (0.25, 0.75)
"""action_mode=wheels: the wheel commands' range when wheel_low/wheel_high are not given. A speed
floor: with wheels in [0, 1] behind a tanh, "stop" is the saturated corner, and one wheel at 1
with the other at 0 turns 3.4x faster than the tightest curve needs."""
PAPER_TASK = {"wheel_low": 0.0, "wheel_high": 1.0, "reward": "lane"}
"""The paper's task, one kwarg set away: `gym.make("duckdrive/LaneFollowing-v0", **PAPER_TASK)`
(torques in [0, 1] and equation 1's reward with its -1000 ending)."""


_scenes_built = 0
"""LaneFollowingEnv scenes this process has built (EGL contexts and pybullet clients live on)."""
_forked_from_a_scene = False


def _after_fork_in_child() -> None:
    global _forked_from_a_scene
    _forked_from_a_scene = _forked_from_a_scene or _scenes_built > 0


os.register_at_fork(after_in_child=_after_fork_in_child)


def _wheel_range(low: float | None, high: float | None) -> tuple[float, float]:
    return (WHEEL_RANGE[0] if low is None else float(low),
            WHEEL_RANGE[1] if high is None else float(high))


def _can_open_window() -> bool:
    """render_mode="human" is offered only where an OpenCV window can open: a display, and an
    OpenCV built with a GUI (opencv-python-headless has none)."""
    if not os.environ.get("DISPLAY"):
        return False
    info = cv2.getBuildInformation()
    gui = next((line for line in info.splitlines() if line.strip().startswith("GUI:")), "")
    return bool(gui) and "NONE" not in gui.upper()


class LaneFollowingEnv(gym.Env):
    """Follow the right lane of a Duckietown-style map from the forward camera."""

    metadata = {"render_modes": ["rgb_array", *(["human"] if _can_open_window() else [])],
                "render_fps": 30}

    def __init__(
        self,
        map: str | Map | list | dict = "large_loop",  # noqa: A002 - the field's name in configs
        map_strict: bool = False,
        reward: Any = None,
        reward_kwargs: dict | None = None,
        observation: str = "pixels",
        obs_height: int = 120,
        obs_width: int = 160,
        action_mode: str = "wheels",
        wheel_low: float | None = None,
        wheel_high: float | None = None,
        max_omega: float = 6.0,
        symmetric_actions: bool = False,
        dt: float = 1.0 / 30.0,
        frame_skip: int = 1,
        start_tile: tuple[int, int] | None = None,
        start_pose: tuple[float, float, float] | None = None,
        start_lateral: float = 0.04,
        start_angle_deg: float = 15.0,
        render: dict | None = None,
        camera: dict | None = None,
        robot: dict | None = None,
        randomize: dict | None = None,
        actuation: dict | None = None,
        movers: dict | None = None,
        optional_objects: bool = False,
        render_mode: str | None = None,
    ):
        super().__init__()
        self._check_arguments(action_mode, wheel_low, wheel_high, frame_skip, observation,
                              render_mode, dt, obs_height, obs_width)
        for name, value, top in (("start_lateral", start_lateral, 0.2),
                                 ("start_angle_deg", start_angle_deg, 90.0)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and 0 <= value <= top):
                raise ValueError(f"env.{name}: need a number in [0, {top}], got {value!r}")
        self.maps = MapSource(map, map_strict)
        self._map_strict, self.optional_objects = bool(map_strict), bool(optional_objects)
        self._prepared: dict[int, tuple[Map, LaneGeometry]] = {}
        self._use_map(self.maps.first())
        self.reward = make_reward(reward, reward_kwargs, default=DEFAULT_REWARD, world="lane")
        self.observation = observation
        self.render_mode = render_mode
        self.action_mode = action_mode
        self.max_omega = float(max_omega)
        self.dt, self.frame_skip = float(dt), int(frame_skip)
        if not self.maps.fixed and (start_tile is not None or start_pose is not None):
            raise ValueError("env.start_tile / env.start_pose name a place on one map, and env.map "
                             "draws a map per episode: leave them unset (starts are drawn, or come "
                             "from each map's own start_pose)")
        self.start_tile = self._checked_start_tile(start_tile)
        self.start_pose = tuple(start_pose) if start_pose is not None else None
        if self.start_pose is not None:
            try:
                self._checked_pose(self.start_pose)
            except ValueError as err:
                raise ValueError(f"env.kwargs.start_pose: {err}") from err
        if self.map.start_tile is not None and self.start_tile is None and self.fixed_start() is None:
            logging.getLogger(__name__).info(
                "map %s names start_tile %s; starts are drawn on every drivable tile (gym-duckietown's "
                "random starts) unless env.kwargs.start_tile=%s is set", self.map.path,
                list(self.map.start_tile), list(self.map.start_tile))
        self.start_lateral = float(start_lateral)
        self.start_angle = math.radians(start_angle_deg)
        self.render_params = params_from(RenderParams, render, "env.render")
        self.robot = params_from(RobotParams, robot, "env.robot")
        self._build_sim2real(camera, randomize, actuation, movers, obs_width, obs_height)
        self._build_spaces(observation, obs_height, obs_width, action_mode, wheel_low, wheel_high,
                           symmetric_actions)
        # Videos play at simulated speed: one env step lasts dt * frame_skip.
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / (self.dt * self.frame_skip)))}
        if _forked_from_a_scene:
            # A forked child inherits the parent's EGL state, and a new context in it hangs
            # (gym.make_vec(..., "async") forks by default after building one env itself).
            raise RuntimeError(
                "LaneFollowingEnv: this process was forked from one that had built a "
                "LaneFollowingEnv, and its renderer cannot start in a fork (it would hang). Start "
                "vector workers with spawn: gym.make_vec(id, n, vectorization_mode='async', "
                "vector_kwargs={'context': 'spawn'}), AsyncVectorEnv(fns, context='spawn'), or "
                "driving.training.factory.make_vector_env")
        global _scenes_built
        _scenes_built += 1
        self.scene = Scene(self.map, self.render_params, self.camera, obs_width, obs_height,
                           lens=self.lens,
                           distractors=self.randomize.distractors if self.randomize.enabled else 0)
        self._index_obstacles()
        self.state = RobotState()
        self._steps = 0
        self._progress = 0.0
        self._travel: DirectionOfTravel | None = None
        self._tile: tuple[int, int] | None = None
        self._trajectory: list[tuple[float, float]] = []
        self._last: StepState | None = None
        self._topdown_base: np.ndarray | None = None

    def _build_sim2real(self, camera, randomize, actuation, movers, obs_width, obs_height) -> None:
        """The camera and its lens, randomisation, actuation and movers, from their config nodes."""
        camera = dict(camera or {})
        lens = params_from(LensParams, camera.pop("lens", None), "env.camera.lens")
        self.camera = params_from(CameraParams, camera, "env.camera")
        if not (math.isfinite(self.camera.fov_y_deg) and 1.0 <= self.camera.fov_y_deg <= 170.0):
            raise ValueError(f"env.camera.fov_y_deg: need a field of view in [1, 170] degrees, got "
                             f"{self.camera.fov_y_deg}")
        self.lens = None if lens.model == "pinhole" else Lens(lens, obs_width, obs_height)
        self.randomize = params_from(RandomizeParams, randomize, "env.randomize")
        self.actuator = Actuator(params_from(ActuationParams, actuation, "env.actuation"),
                                 self.dt * self.frame_skip)
        self._mover_params = params_from(MoverParams, movers, "env.movers")
        self.movers = Movers(list(enumerate(self.map.objects)), self.geometry, self._mover_params)
        self._image_knobs: ImageKnobs | None = None
        self._mover_hit = False

    def _check_arguments(self, action_mode, wheel_low, wheel_high, frame_skip, observation,
                         render_mode, dt, obs_height, obs_width) -> None:
        """Bad arguments fail here, before any world is built, naming the field."""
        if action_mode not in ACTION_MODES:
            raise ValueError(f"env.action_mode: {action_mode!r} is not one of {ACTION_MODES}")
        if action_mode != "wheels" and (wheel_low, wheel_high) != (None, None):
            raise ValueError(f"env.wheel_low/wheel_high ({wheel_low}, {wheel_high}) bound the wheel "
                             f"commands of action_mode=wheels; action_mode={action_mode} commands "
                             "(v, steering) and would ignore them (a speed floor would silently go)")
        low, high = _wheel_range(wheel_low, wheel_high)
        if not (-1.0 <= low < high <= 1.0):
            raise ValueError(f"env.wheel_low/wheel_high: need -1 <= low < high <= 1, got {low}, {high}")
        if frame_skip < 1:
            raise ValueError(f"env.frame_skip: must be >= 1, got {frame_skip}")
        if observation not in OBSERVATIONS:
            raise ValueError(f"env.observation: {observation!r} is not one of {OBSERVATIONS}")
        if render_mode == "human" and "human" not in self.metadata["render_modes"]:
            raise ValueError("render_mode='human' needs a display and an OpenCV with a GUI (DISPLAY "
                             "set, opencv-python rather than opencv-python-headless): this machine "
                             "is headless or its OpenCV has no GUI. Use render_mode='rgb_array' (env.render() returns camera | "
                             "top-down) and `duckdrive render` for videos")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: {render_mode!r} not in {self.metadata['render_modes']}")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"env.dt: must be a positive number of seconds, got {dt}")
        if not (8 <= int(obs_height) <= MAX_OBS_SIDE and 8 <= int(obs_width) <= MAX_OBS_SIDE):
            raise ValueError(f"env.obs_height/obs_width: need 8 to {MAX_OBS_SIDE} pixels a side, got "
                             f"{obs_height} x {obs_width}")

    def _build_spaces(self, observation, obs_height, obs_width, action_mode, wheel_low, wheel_high,
                      symmetric_actions) -> None:
        if observation == "state":
            # The control that separates RL from perception: what the PD expert reads.
            self.observation_space = spaces.Box(-np.inf, np.inf, (len(STATE_FIELDS),), np.float32)
        else:
            self.observation_space = spaces.Box(0, 255, (obs_height, obs_width, 3), np.uint8)
        # The robot's own command range; symmetric_actions=true exposes [-1, 1] on both
        # axes instead (what SB3 and tanh policies expect) and maps it onto this range.
        if action_mode == "wheels":
            wheel_low, wheel_high = _wheel_range(wheel_low, wheel_high)
            self.command_low = np.array([wheel_low, wheel_low], np.float32)
            self.command_high = np.array([wheel_high, wheel_high], np.float32)
        else:
            self.command_low = np.array([0.0, -1.0], np.float32)
            self.command_high = np.array([1.0, 1.0], np.float32)
        self.symmetric_actions = bool(symmetric_actions)
        if self.symmetric_actions:
            self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        else:
            self.action_space = spaces.Box(self.command_low, self.command_high, dtype=np.float32)

    def _index_obstacles(self) -> None:
        # As gym-duckietown: only objects whose footprint reaches a drivable
        # tile can be hit or crowd the robot (a house in a grass block cannot).
        moving = self.movers.indices
        objs = [o for k, o in enumerate(self.map.objects)
                if o.collidable and k not in moving and self.map.reaches_drivable(o)]
        self._obj_boxes = [np.array(footprint_corners(o.x, o.y, o.heading, *o.footprint)) for o in objs]
        self._obj_centres = np.array([[o.x, o.y] for o in objs]).reshape(-1, 2)
        self._obj_radii = np.array([SAFETY_RAD_MULT * max(o.footprint) / 2 for o in objs])
        # How far an object's centre can be from the robot's axle point with the two
        # footprints still touching: its half-diagonal plus the robot's farthest corner
        # (a fixed cut-off let large or scaled objects, a house, be driven through).
        robot_reach = max(math.hypot(cx, cy) for cx, cy in footprint_corners(
            0.0, 0.0, 0.0, self.robot.length, self.robot.width, self.robot.footprint_offset))
        self._obj_reach = np.array([math.hypot(*o.footprint) / 2 + robot_reach for o in objs])
        self._agent_radius = SAFETY_RAD_MULT * max(self.robot.length, self.robot.width) / 2

    def _checked_start_tile(self, start_tile) -> tuple[int, int] | None:
        if start_tile is None:
            return None
        key = tuple(int(v) for v in start_tile)
        if key not in self.geometry.points:
            raise ValueError(f"env.start_tile: {list(key)} is not a drivable tile of map "
                             f"{self.map.path} (drivable: {sorted(self.geometry.points)[:8]}...)")
        return key

    def _checked_pose(self, pose) -> tuple[float, float, float]:
        """A finite pose on the map's road; an error names it before the robot moves."""
        values = np.asarray(pose, dtype=np.float64).reshape(-1)
        if values.shape != (3,) or not np.all(np.isfinite(values)):
            raise ValueError(f"reset pose must be 3 finite numbers [x, y, heading], got {pose}")
        x, y, heading = (float(v) for v in values)
        if not self.geometry.on_road((x, y)):
            raise ValueError(f"reset pose ({x:.3f}, {y:.3f}) is off the road of map {self.map.path}")
        return x, y, heading

    # -- poses -----------------------------------------------------------------
    def fixed_start(self) -> tuple[float, float, float] | None:
        """The pose every reset without options starts from (env.kwargs.start_pose, else the map's
        start_pose unless env.kwargs.start_tile asks for draws on a tile); None: drawn each time."""
        if self.start_pose is not None:
            return self.start_pose
        if self.map.start_pose is not None and self.start_tile is None:
            return self.map.start_pose
        return None

    def sample_pose(self, rng: np.random.Generator | None = None) -> tuple[float, float, float]:
        """A random collision-free pose near a right-lane centre, heading near the lane."""
        rng = rng if rng is not None else self.np_random
        keys = [self.start_tile] if self.start_tile is not None else sorted(self.geometry.points)
        for _ in range(200):
            key = keys[int(rng.integers(len(keys)))]
            pts, tan = self.geometry.points[key], self.geometry.tangents[key]
            k = int(rng.integers(len(pts)))
            s = int(rng.integers(3, pts.shape[1] - 3))
            (px, py), (tx, ty) = pts[k, s], tan[k, s]
            off = rng.uniform(-self.start_lateral, self.start_lateral)
            x, y = px - ty * off, py + tx * off
            heading = math.atan2(ty, tx) + rng.uniform(-self.start_angle, self.start_angle)
            if not self._collides(x, y, heading) and self.geometry.on_road((x, y)):
                return float(x), float(y), float(math.atan2(math.sin(heading), math.cos(heading)))
        raise RuntimeError(f"map {self.map.path}: found no collision-free start pose in 200 tries")

    def _collides(self, x: float, y: float, heading: float) -> bool:
        return self._collision(x, y, heading) is not None

    def _collision(self, x: float, y: float, heading: float) -> str | None:
        """What the robot's footprint at this pose hits: "static", "mover" or None."""
        if not self._obj_boxes and not self.movers.movers:
            return None
        robot = np.array(footprint_corners(x, y, heading, self.robot.length, self.robot.width,
                                           self.robot.footprint_offset))
        if self._obj_boxes:
            near = np.linalg.norm(self._obj_centres - np.array([x, y]), axis=1) <= self._obj_reach
            if any(boxes_overlap(robot, self._obj_boxes[k]) for k in np.flatnonzero(near)):
                return "static"
        if any(boxes_overlap(robot, box) for box in self.movers.boxes()):
            return "mover"
        return None

    def teleport(self, x: float, y: float, heading: float) -> np.ndarray:
        """Move the robot (frame collection); returns the new camera image. Counters are kept."""
        self.state = RobotState(x, y, heading)
        self._tile = self.map.tile_at(x, y)
        return self._observe()

    # -- maps ------------------------------------------------------------------------
    def _use_map(self, m: Map) -> None:
        """Make `m` the env's map (without its `optional` objects unless asked for) and its lanes."""
        self._source_map = m
        prepared = self._prepared.get(id(m))
        if prepared is None:
            # A map's `optional` objects are there only when asked for (duckietown-world's meaning).
            kept = m if self.optional_objects else replace(m, objects=[o for o in m.objects if not o.optional])
            # LaneGeometry itself, not world.lanes.geometry(): that cache keeps every map it saw.
            prepared = (kept, LaneGeometry(kept))
            if any(m is listed for listed in self.maps.maps):  # a list's maps come back: keep them
                self._prepared[id(m)] = prepared
        self.map, self.geometry = prepared

    def _episode_map(self, requested: Any) -> None:
        """Put this episode's map in place: reset's options["map"], else one drawn from env.map."""
        if requested is not None:
            m = load_episode_map(requested, self._map_strict)
        elif self.maps.fixed:
            m = self.maps.maps[0]
        else:
            m = self.maps.draw(self.np_random)
        if m is self._source_map:
            return
        self._use_map(m)
        self.scene.load_map(self.map)
        self.movers = Movers(list(enumerate(self.map.objects)), self.geometry, self._mover_params)
        self._index_obstacles()
        self._topdown_base = None

    # -- gym API -----------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if getattr(self, "scene", None) is None:
            raise RuntimeError("LaneFollowingEnv: reset() after close(); make a new env")
        super().reset(seed=seed)
        options = options or {}
        self._episode_map(options.get("map"))  # first: a seed names its episode's map
        self.movers.reset(self.np_random if self.movers.movers else None)
        self._place_movers()
        self.actuator.reset(self.np_random)
        pose = options.get("pose") or self.fixed_start()
        x, y, heading = self._checked_pose(pose) if pose is not None else self.sample_pose()
        self.state = RobotState(x, y, heading)
        self._steps = 0
        self._progress = 0.0
        self._tile = self.map.tile_at(x, y)
        self._trajectory = [(x, y)]
        self.reward.reset()
        # only where a reward term reads it: one more lane-pose lookup per step
        self._travel = (DirectionOfTravel(self.geometry, (x, y), heading)
                        if "directed_progress" in getattr(self.reward, "needs", ()) else None)
        if self.randomize.enabled:  # after the pose: a seed starts where it did without randomisation
            self.scene.set_appearance(draw_appearance(self.randomize, self.np_random, self.map,
                                                      self.camera, len(self.map.objects)))
            self._image_knobs = ImageKnobs.draw(self.randomize, self.np_random)
        self._mover_hit = False
        lp = self.geometry.lane_pose((x, y), heading)
        self._last = self._make_state(lp, (0.0, 0.0), (), 0.0, False, False, False)
        obs = self._observe()
        return obs, self._info(self._last, {})

    def _command(self, action: np.ndarray) -> np.ndarray:
        """The robot's command for an action of the action space (symmetric: [-1, 1] mapped)."""
        if not self.symmetric_actions:
            return action
        return self.command_low + (action + 1.0) / 2.0 * (self.command_high - self.command_low)

    def _wheels(self, action: np.ndarray) -> tuple[float, float]:
        if self.action_mode == "wheels":
            return float(action[0]), float(action[1])
        v = float(action[0]) * self.robot.max_wheel_speed
        omega = float(action[1]) * self.max_omega
        half = 0.5 * omega * self.robot.wheel_baseline
        return (v - half) / self.robot.max_wheel_speed, (v + half) / self.robot.max_wheel_speed

    def step(self, action):
        if getattr(self, "scene", None) is None:
            raise RuntimeError("LaneFollowingEnv: step() after close(); make a new env")
        if self._last is None:
            raise RuntimeError("LaneFollowingEnv: step() before reset()")
        action = checked_action(action, self.action_space.low, self.action_space.high)
        wl, wr = self.actuator(*self._wheels(self._command(action)), self.np_random)
        v, omega = wheel_velocities(wl, wr, self.robot)
        x0, y0 = self.state.x, self.state.y
        collided = off_road = False
        for _ in range(self.frame_skip):
            self.movers.step(self.dt)
            s = self.state = integrate(self.state, v, omega, self.dt)
            hit = self._collision(s.x, s.y, s.heading)
            collided, self._mover_hit = hit is not None, hit == "mover"
            lp, on_road = self.geometry.pose_and_road((s.x, s.y), s.heading)
            off_road = not on_road
            if collided or off_road:
                break
        self._place_movers()
        self._steps += 1
        x, y = self.state.x, self.state.y
        self._trajectory.append((x, y))
        progress = 0.0
        if lp is not None:
            progress = (x - x0) * lp.tangent[0] + (y - y0) * lp.tangent[1]
        self._progress += progress
        directed = (self._travel.step((x0, y0), (x, y), self.state.heading)
                    if self._travel is not None else 0.0)
        tile, prev_tile = self.map.tile_at(x, y), self._tile
        new_tile = tile != prev_tile
        self._tile = tile
        state = self._make_state(lp, (wl, wr), tuple(float(a) for a in action), progress,
                                 new_tile, collided, off_road, directed, prev_tile)
        total, terms = self.reward.compute(state)
        self._last = state
        obs = self._observe()
        return obs, float(total), bool(collided or off_road), False, self._info(state, terms)

    def _place_movers(self) -> None:
        for m in self.movers.movers:
            self.scene.move(self.scene.object_ids[m.index], m.x, m.y, m.heading)

    def _make_state(self, lp: LanePose | None, wheels, action, progress, new_tile, collided,
                    off_road, directed_progress: float = 0.0,
                    prev_tile: tuple[int, int] | None = None) -> StepState:
        s = self.state
        centres, radii = self._obj_centres, self._obj_radii
        if self.movers.movers:
            centres = np.concatenate([centres, self.movers.centres()])
            radii = np.concatenate([radii, [SAFETY_RAD_MULT * max(m.obj.footprint) / 2
                                            for m in self.movers.movers]])
        prox = proximity_penalty(np.array([s.x, s.y]), self._agent_radius, centres, radii)
        lane = dict(on_lane=False, lane_dist=0.0, lane_dot_dir=0.0, lane_angle=0.0, lane_speed=0.0)
        if lp is not None:
            lane = dict(on_lane=True, lane_dist=lp.dist, lane_dot_dir=lp.dot_dir, lane_angle=lp.angle,
                        lane_speed=s.v * lp.dot_dir)
        return StepState(step=self._steps, dt=self.dt * self.frame_skip, x=s.x, y=s.y,
                         heading=s.heading, v=s.v, omega=s.omega, wheels=tuple(wheels),
                         action=action, progress=progress, directed_progress=directed_progress,
                         tile=self._tile, new_tile=new_tile, prev_tile=prev_tile,
                         collided=collided, off_road=off_road, proximity_penalty=prox,
                         max_steps=self._max_steps, **lane)

    episode_limit: int | None = None
    """The TimeLimit's step limit, which the env cannot see from inside: the factory sets it
    (driving.training.factory.make_env); StepState.max_steps reports it."""

    @property
    def _max_steps(self) -> int:
        """The episode limit: episode_limit, else the spec's, else the registration's 500."""
        if self.episode_limit:
            return int(self.episode_limit)
        spec = getattr(self, "spec", None)
        return int(spec.max_episode_steps) if spec is not None and spec.max_episode_steps else 500

    def _info(self, state: StepState, terms: dict) -> dict:
        info = {name: getattr(state, name) for name in LANE_INFO}
        info["lane_progress_total"] = self._progress
        info["collided_mover"] = bool(state.collided and self._mover_hit)
        info["reward_terms"] = dict(terms)
        return info

    def _observe(self) -> np.ndarray:
        if self.observation == "state":
            return self._state_observation()
        return self.camera_image()

    def camera_image(self, noise: bool = True) -> np.ndarray:
        """The observed camera image (randomised: with this episode's exposure, blur and,
        if `noise`, a fresh draw of pixel noise; videos ask for none, so they draw nothing)."""
        img = self.scene.render_camera(self.state.x, self.state.y, self.state.heading)
        if self._image_knobs is None:
            return img
        knobs = self._image_knobs if noise else replace(self._image_knobs, noise_std=0.0)
        return knobs.apply(img, self.np_random)

    def _state_observation(self) -> np.ndarray:
        """STATE_FIELDS, scaled to about [-1, 1]: lateral error in 10 cm, curvature in 1/(5 m)."""
        s = self.state
        lp = self.geometry.lane_pose((s.x, s.y), s.heading)
        out = np.zeros(len(STATE_FIELDS), np.float32)
        if lp is not None:
            out[:3] = (lp.dist / 0.1, lp.angle, 1.0)
            for k, d in enumerate(LOOKAHEAD_M):
                ahead = self.geometry.lane_pose(
                    (lp.point[0] + d * lp.tangent[0], lp.point[1] + d * lp.tangent[1]),
                    math.atan2(lp.tangent[1], lp.tangent[0]))
                out[3 + k] = (ahead.curvature if ahead is not None else lp.curvature) / 5.0
        prev = self._last.action if self._last is not None and self._last.action else (0.0, 0.0)
        out[6:] = (s.v / self.robot.max_wheel_speed, s.omega / 10.0, *prev[:2])
        return out

    def lane_pose(self) -> LanePose | None:
        """The robot's current lane pose, with progress since reset filled in."""
        lp = self.geometry.lane_pose((self.state.x, self.state.y), self.state.heading)
        return None if lp is None else replace(lp, progress=self._progress)

    # -- rendering for videos -----------------------------------------------------
    def topdown(self, size: int = 240) -> np.ndarray:
        """Top-down view of the map (cropped to it) with objects, trajectory and robot; size rows."""
        gt = self.scene.ground
        ts = self.map.tile_size
        w, h = self.map.extent
        x0, y0 = -0.25 * ts, h + 0.25 * ts
        lo = gt.world_to_px(np.array([x0, y0]))
        hi = gt.world_to_px(np.array([w + 0.25 * ts, -0.25 * ts]))
        scale = size / (h + 0.5 * ts)
        if self._topdown_base is None or self._topdown_base.shape[0] != size:
            crop = gt.image[int(lo[1]):int(np.ceil(hi[1])), int(lo[0]):int(np.ceil(hi[0]))]
            width = int(round((w + 0.5 * ts) * scale))
            base = TopDown(cv2.resize(crop, (width, size), interpolation=cv2.INTER_AREA), x0, y0, scale)
            moving = self.movers.indices
            for k, o in enumerate(self.map.objects):
                if o.collidable and k not in moving:
                    base.polygon(footprint_corners(o.x, o.y, o.heading, *o.footprint), (255, 140, 0))
            self._topdown_base = base.image
        draw = TopDown(self._topdown_base, x0, y0, scale)
        for m in self.movers.movers:  # where they are now
            draw.polygon(m.corners().tolist(), (255, 200, 0))
        draw.polyline(self._trajectory, (255, 60, 200))
        s, r = self.state, self.robot
        draw.robot(footprint_corners(s.x, s.y, s.heading, r.length * 1.3, r.width * 1.3),
                   s.x, s.y, s.heading, (30, 90, 255), 0.12)
        return draw.image

    def render(self):
        if self.render_mode == "human":
            cv2.imshow("duckdrive", cv2.cvtColor(self._frame(), cv2.COLOR_RGB2BGR))
            cv2.waitKey(1)
            return None
        if self.render_mode != "rgb_array":
            return None
        return self._frame()

    def _frame(self) -> np.ndarray:
        cam = self.camera_image(noise=False)
        h = 240
        cam = cv2.resize(cam, (int(round(cam.shape[1] * h / cam.shape[0])), h), interpolation=cv2.INTER_NEAREST)
        return np.ascontiguousarray(np.concatenate([cam, self.topdown(h)], axis=1))

    def close(self):
        if getattr(self, "scene", None) is not None:
            self.scene.close()
            self.scene = None
