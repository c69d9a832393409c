"""Episode metrics per env, and the one eval schema they all report in.

A metric object follows one episode (`begin`, `step`, `end`) and says where
evaluation episodes start (`starts`). Objects are registered per env id, so the
evaluator never guesses an env's kind from its attributes.

The eval schema (eval.jsonl, results.json, compare_runs): every episode is a
flat record with

    episode_return, episode_length  the same names in every env
    terminated, truncated           0/1
    success                         0/1: lane: per kind of map (LaneMetrics, map_kind);
                                    navigation: the goal reached; other envs: not terminated
    reward_terms/<term>             each reward term summed over the episode
    ...                             the env's own metrics (LaneMetrics, NavMetrics below)

and an evaluation summary holds, for each key, its mean over the episodes
(NaN values, such as the path ratio of a missed goal, are left out of the mean),
plus episode_return_std/_min/_max and `episodes`. A name means the same thing
wherever it appears.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from driving.world.lanes import INTERSECTIONS, LANE_OFFSET, RIGHT_ROAD_EDGE, DirectionOfTravel

EVAL_SEED_OFFSET = 10_000
"""A run with seed s evaluates on starts drawn from seed s + EVAL_SEED_OFFSET (eval.seed=null)."""


@dataclass(frozen=True)
class Start:
    """How one evaluation episode begins: a reset seed and reset options."""

    seed: int
    options: dict = field(default_factory=dict)


COMMON_KEYS = ("episode_return", "episode_length", "terminated", "truncated")
"""Summary keys of every env's evaluation, besides its metric object's KEYS."""


class EpisodeMetrics(Protocol):
    criterion: str
    """The summary key the best checkpoint maximises."""
    KEYS: tuple[str, ...]
    """The keys `end` returns (a test holds them equal)."""

    def starts(self, env: Any, n: int, seed: int) -> list[Start]: ...
    def begin(self, env: Any, info: dict) -> None: ...
    def step(self, env: Any, info: dict) -> None: ...
    def end(self, env: Any, info: dict, terminated: bool) -> dict[str, float]: ...


class ReturnMetrics:
    """Any env: the return alone (Pendulum and other Gymnasium envs)."""

    criterion = "episode_return"
    KEYS = ("success",)

    def starts(self, env: Any, n: int, seed: int) -> list[Start]:
        return [Start(seed + k) for k in range(n)]

    def begin(self, env: Any, info: dict) -> None:
        pass

    def step(self, env: Any, info: dict) -> None:
        pass

    def end(self, env: Any, info: dict, terminated: bool) -> dict[str, float]:
        return {"success": float(not terminated)}


def lap_min_tiles(n_drivable: int) -> int:
    """Distinct tiles a lap must cover before the start tile counts again."""
    return max(3, math.ceil(0.5 * n_drivable))


LAP_MIN_TRAVEL = 0.5
"""A lap must also travel, in one direction, at least this many tile lengths per distinct tile
it covered (net metres of DirectionOfTravel since the last time it entered the start tile): a
loop travels about one tile length or more per tile it covers, out and back along the same
tiles nearly none, so a U-turn half-way round and the drive back to the start is no lap."""


TOWN_SUCCESS_M = 10.0
"""Success on a town map (one with intersections, where a lap has no single meaning): this many
metres of driven_lanedir_consec_m, in the lane's direction without leaving the lane, and no
termination. About 17 tile lengths, a little more than once round the shipped town's 16-tile
ring road; 17 s at the PD expert's 0.6 m/s, half of the evaluation's 1000 steps (33 s)."""

SAME_WAY_DEG = 135.0
"""Largest angle between the lane the robot faces and the direction of travel at which that lane
is still the direction of travel's (LaneMetrics._lane_step): halfway between a junction turn's
90 degrees and the opposite lane's 180."""

MAP_KINDS = ("loop", "open", "town")
"""What `success` means on a lane map (map_kind): loop: a lap without leaving the lane; open: a
road with ends, one reached without leaving the lane; town: TOWN_SUCCESS_M in the lane."""


def road_ends(geometry: Any) -> list[tuple[np.ndarray, np.ndarray]]:
    """(point, outward unit tangent) of each lane end with no lane of the next tile to join: the
    edges where the road stops (a straight road's two ends; none on a loop or a closed town)."""
    ends = []
    for cps in geometry.control.values():
        for c in cps:
            end, t = c[3], (c[3] - c[2]) / np.linalg.norm(c[3] - c[2])
            nxt = geometry.map.tile_at(*(end + 1e-3 * t))
            starts = geometry.control.get(nxt)
            if starts is None or not np.any(np.linalg.norm(starts[:, 0] - end, axis=1) < 1e-6):
                ends.append((end, t))
    return ends


def map_kind(geometry: Any) -> str:
    """One of MAP_KINDS, from the map's tiles: "town" where any tile is an intersection, else
    "open" where a lane ends (road_ends), else "loop" (every lane continues: closed loops)."""
    if any(kind in INTERSECTIONS for kind in geometry.kinds.values()):
        return "town"
    return "open" if road_ends(geometry) else "loop"


class LaneMetrics:
    """How well the robot drives, not just its reward: the paper's spinning policy scores
    well on reward and zero here.

    lane_distance_m (metres along the lane the robot faces), clean_lane_distance_m (the same, 0
    for an episode that terminated; circles score there, so it is no default criterion),
    net_lane_distance_m (|metres along the lane in the direction of travel the episode
    started in|: the lane pose follows the heading, so a robot driving circles gains
    lane_distance_m in both halves of each circle; here the halves cancel, while a U-turn
    and driving on the other way still counts), clean_net_lane_distance_m (the same, 0 for an
    episode that terminated: the best-checkpoint criterion, which a circling policy cannot
    game), path_length_m,
    tiles_visited, laps (entries into the start tile after covering half the map's tiles
    and travelling round them, not out and back: LAP_MIN_TRAVEL), mean/median |lateral| and |heading error| while on the lane,
    off_lane_steps, collided, off_road, mean_abs_omega (rad/s),
    net_displacement_per_step_m (near 0 with a high |omega|: spinning), survival_time_s,
    centred_lane_distance_m (clean lane metres, each step's progress weighted by
    1 - |lateral| / CENTRE_TOLERANCE_M, floored at 0, and 0 off the lane: among policies
    that all lap, it prefers the one nearest the lane centre; `eval.criterion` picks it).

    AIDO lane following's metrics (duckietown-world's rules: survival_time, driven_lanedir_consec,
    deviation-center-line, in-drivable-lane), on *the lane*: the right lane of the direction of
    travel the episode started in (DirectionOfTravel: it follows the road through curves and
    junctions and does not turn round with the robot). Each step the robot is *in the lane*
    when the lane pose of the step (the lane the robot faces, on a drivable tile) is a lane of
    the direction of travel (its tangent within SAME_WAY_DEG of it), the robot's centre lies
    between the road's right edge and the centre line (-RIGHT_ROAD_EDGE to +LANE_OFFSET tile
    sizes from the lane centre, + to the left) and its heading is within 90 degrees of the
    lane's (AIDO's test of a lane pose).

    survival_time_s: seconds until the episode ended: at the collision or the exit from the road
    that terminated it, else its full length. driven_lanedir_consec_m: the largest net progress
    along the lane (the step's displacement projected on the lane tangent, signed, summed) over
    any run of consecutive steps all in the lane. A U-turn leaves the lane (the heading turns
    against it) and driving back is out of it (the lane it faces runs against the direction of
    travel), so neither earns anything; a circle is in the lane only on its forward arcs,
    broken by its backward ones, so it earns at most its diameter however often it is driven;
    driving back and forth in the lane earns the forward stretch once. AIDO's own code sums the
    forward steps on lane segments consistent with the start; on an episode that never leaves
    the lane the two agree. deviation_center_line_m: the mean of |lateral distance from the
    lane centre| over the steps on a lane of the direction of travel (metres; AIDO reports the
    time integral, which is this times the time spent there: the mean compares episodes of
    different lengths). in_drivable_lane_s: seconds out of the lane (AIDO counts the time
    outside), the step that left the road included.

    success by map_kind (MAP_KINDS): loop: a lap (see laps) during which every step was in the
    lane, and no termination; open road: the episode ends by driving out of a road end
    (road_ends) in the lane's direction, every step before it in the lane, no collision;
    town: driven_lanedir_consec_m >= TOWN_SUCCESS_M and no termination.
    """

    criterion = "clean_net_lane_distance_m"
    saved_null_criterion = "clean_lane_distance_m"
    """The criterion of a run whose config saved `eval.criterion: null` (the default it resolved
    to when it ran, which a circling policy can game); a resume of such a run is told to name it."""
    KEYS = ("success", "lane_distance_m", "clean_lane_distance_m", "centred_lane_distance_m",
            "net_lane_distance_m", "clean_net_lane_distance_m", "path_length_m", "tiles_visited",
            "laps", "mean_abs_lateral_m",
            "median_abs_lateral_m", "mean_abs_heading_rad", "median_abs_heading_rad",
            "off_lane_steps", "collided", "off_road", "mean_abs_omega",
            "net_displacement_per_step_m", "survival_time_s", "driven_lanedir_consec_m",
            "deviation_center_line_m", "in_drivable_lane_s")
    CENTRE_TOLERANCE_M = 0.1
    """|lateral| at which a step's progress stops counting for centred_lane_distance_m
    (about the half-width of a Duckietown lane)."""

    def starts(self, env: Any, n: int, seed: int) -> list[Start]:
        """n start poses for the env's map, the same for every policy evaluated with this seed.

        An env with a fixed start (env.kwargs.start_pose, or the map's start_pose) is evaluated
        from it: the pose it trained from, in every episode."""
        maps = getattr(env.unwrapped, "maps", None)
        if maps is not None and not maps.fixed:
            # maps drawn per episode: reset(seed) draws the map and its start pose, so episode
            # k is the same map and pose for every policy (a pose drawn here would belong to
            # the env's current map only)
            return [Start(seed + k) for k in range(n)]
        fixed = env.unwrapped.fixed_start()
        if fixed is not None:
            return [Start(seed + k, {"pose": fixed}) for k in range(n)]
        rng = np.random.default_rng(seed)
        return [Start(seed + k, {"pose": env.unwrapped.sample_pose(rng)}) for k in range(n)]

    def begin(self, env: Any, info: dict) -> None:
        self.need = lap_min_tiles(len(env.unwrapped.map.drivable_tiles()))
        self.start_xy = self.prev_xy = np.array([info["x"], info["y"]])
        self.start_tile = self.prev_tile = info["tile"]
        self.visited, self.since_lap = {self.start_tile}, set()
        self.tile_size = float(env.unwrapped.map.tile_size)
        self.mark_lane_m = self.mark_directed_m = 0.0  # at the last entry into the start tile
        self.lateral, self.heading, self.omega = [], [], []
        self.lane_m = self.path_m = self.centred_m = self.directed_m = 0.0
        self.laps = self.off_lane = self.steps = 0
        self.geometry = env.unwrapped.geometry
        self.travel = DirectionOfTravel(self.geometry, self.start_xy, float(info.get("heading", 0.0)))
        self.kind = map_kind(self.geometry)
        self.ends = road_ends(self.geometry) if self.kind == "open" else []
        self.out_of_lane = self.deviation_n = self.clean_laps = 0
        self.deviation_m = self.consec_m = self.best_consec_m = 0.0
        self.out_since_mark = self.end_reached = False
        self.last_tangent: np.ndarray | None = None  # the lane's direction at the last lane pose

    def step(self, env: Any, info: dict) -> None:
        self.steps += 1
        self.lane_m += float(info["progress"])
        xy = np.array([info["x"], info["y"]])
        self.path_m += float(np.linalg.norm(xy - self.prev_xy))
        heading = float(info.get("heading", 0.0))
        self.directed_m += self.travel.step(self.prev_xy, xy, heading)
        in_lane = self._lane_step(info, heading)
        if not in_lane and bool(info.get("off_road")) and not bool(info.get("collided")):
            self.end_reached = self.out_of_lane == 0 and self._through_road_end(xy)
        self.out_of_lane += not in_lane
        self.out_since_mark |= not in_lane
        self.prev_xy = xy
        self.omega.append(abs(float(info["omega"])))
        if info["on_lane"]:
            self.lateral.append(abs(float(info["lane_dist"])))
            self.heading.append(abs(float(info["lane_angle"])))
            self.centred_m += float(info["progress"]) * max(
                0.0, 1.0 - self.lateral[-1] / self.CENTRE_TOLERANCE_M)
        else:
            self.off_lane += 1
        tile = info["tile"]
        if tile is not None and tile != self.prev_tile:
            self.visited.add(tile)
            if tile == self.start_tile:
                travelled = abs(self.directed_m - self.mark_directed_m)
                if (len(self.since_lap) >= self.need and self.lane_m > self.mark_lane_m
                        and travelled >= LAP_MIN_TRAVEL * self.tile_size * len(self.since_lap)):
                    self.laps += 1
                    self.clean_laps += not self.out_since_mark
                self.since_lap = set()
                self.out_since_mark = False
                self.mark_lane_m, self.mark_directed_m = self.lane_m, self.directed_m
            else:
                self.since_lap.add(tile)
        self.prev_tile = tile

    def _lane_step(self, info: dict, heading: float) -> bool:
        """Update the AIDO metrics with one step's info; whether the robot is now in the lane.

        The step's lane pose (info's, the lane the robot faces) is the lane of the direction of
        travel when its tangent runs within SAME_WAY_DEG of DirectionOfTravel's lane direction:
        the opposite lane runs 180 degrees from it, while a turn through a junction drifts up to
        90 degrees from it (there DirectionOfTravel keeps the straight path until the turn's
        end)."""
        ref = self.travel.ref
        in_lane = False
        if info.get("on_lane") and ref is not None:
            tangent = heading - float(info["lane_angle"])
            if math.cos(tangent - ref) > math.cos(math.radians(SAME_WAY_DEG)):
                dist, ts = float(info["lane_dist"]), self.tile_size
                self.deviation_m += abs(dist)
                self.deviation_n += 1
                in_lane = (-RIGHT_ROAD_EDGE * ts <= dist <= LANE_OFFSET * ts
                           and math.cos(float(info["lane_angle"])) >= 0.0)
                self.last_tangent = np.array([math.cos(tangent), math.sin(tangent)])
        # Kadane's running best: the best net progress of a run of in-lane steps ending here.
        self.consec_m = max(0.0, self.consec_m + float(info["progress"])) if in_lane else 0.0
        self.best_consec_m = max(self.best_consec_m, self.consec_m)
        return in_lane

    def _through_road_end(self, xy: np.ndarray) -> bool:
        """Whether xy lies just past a road end, reached in the lane's direction: beyond the
        end's edge, within half a tile of its lane centre along the edge."""
        if self.last_tangent is None:
            return False
        for end, t in self.ends:
            rel = xy - end
            along, across = float(rel @ t), abs(float(rel[0] * t[1] - rel[1] * t[0]))
            if along >= 0.0 and across < 0.5 * self.tile_size and float(self.last_tangent @ t) > 0.0:
                return True
        return False

    def success(self, terminated: bool, collided: bool) -> bool:
        """Success as the map's kind defines it (MAP_KINDS, the class docstring)."""
        if self.kind == "open":
            return self.end_reached and not collided
        if self.kind == "town":
            return self.best_consec_m >= TOWN_SUCCESS_M and not terminated
        return self.clean_laps >= 1 and not terminated

    def end(self, env: Any, info: dict, terminated: bool) -> dict[str, float]:
        def stat(values: list[float], fn) -> float:
            return float(fn(values)) if values else 0.0

        dt = float(info["dt"])
        return {
            "success": float(self.success(terminated, bool(info["collided"]))),
            "lane_distance_m": self.lane_m,
            "clean_lane_distance_m": 0.0 if terminated else self.lane_m,
            "centred_lane_distance_m": 0.0 if terminated else self.centred_m,
            "net_lane_distance_m": abs(self.directed_m),
            "clean_net_lane_distance_m": 0.0 if terminated else abs(self.directed_m),
            "path_length_m": self.path_m,
            "tiles_visited": float(len(self.visited - {None})),
            "laps": float(self.laps),
            "mean_abs_lateral_m": stat(self.lateral, np.mean),
            "median_abs_lateral_m": stat(self.lateral, np.median),
            "mean_abs_heading_rad": stat(self.heading, np.mean),
            "median_abs_heading_rad": stat(self.heading, np.median),
            "off_lane_steps": float(self.off_lane),
            "collided": float(bool(info["collided"])),
            "off_road": float(bool(info["off_road"])),
            "mean_abs_omega": stat(self.omega, np.mean),
            "net_displacement_per_step_m":
                float(np.linalg.norm(self.prev_xy - self.start_xy)) / max(1, self.steps),
            "survival_time_s": self.steps * dt,
            "driven_lanedir_consec_m": self.best_consec_m,
            "deviation_center_line_m": self.deviation_m / max(1, self.deviation_n),
            "in_drivable_lane_s": self.out_of_lane * dt,
        }


class NavMetrics:
    """Goal navigation over seeded scenarios (a reset seed fixes arena, start and goal).

    reached_goal, collided, timed_out (0/1; their means are the goal, collision and
    time-out rates), path_ratio (path length over the straight line from the start
    to the goal region; NaN when the goal was missed), time_s, straight_line_m.
    """

    criterion = "reached_goal"
    KEYS = ("success", "reached_goal", "collided", "timed_out", "path_ratio", "time_s",
            "straight_line_m")

    def starts(self, env: Any, n: int, seed: int) -> list[Start]:
        return [Start(seed + k) for k in range(n)]

    def begin(self, env: Any, info: dict) -> None:
        self.straight = max(0.0, float(info["start_goal_distance"]) - float(env.unwrapped.goal_radius))
        self.steps = 0

    def step(self, env: Any, info: dict) -> None:
        self.steps += 1

    def end(self, env: Any, info: dict, terminated: bool) -> dict[str, float]:
        goal, collided = bool(info.get("reached_goal")), bool(info.get("collided"))
        path = float(info["path_length"])
        return {
            "success": float(goal),
            "reached_goal": float(goal),
            "collided": float(collided and not goal),
            "timed_out": float(not goal and not collided),
            "path_ratio": path / self.straight if goal and self.straight > 0 else math.nan,
            "time_s": self.steps * float(env.unwrapped.dt),
            "straight_line_m": self.straight,
        }


METRICS: dict[str, type] = {
    "duckdrive/LaneFollowing-v0": LaneMetrics,
    "duckdrive/GoalNavigation-v0": NavMetrics,
}


def metrics_class(env_id: str) -> type:
    """The registered metric class of an env id (ReturnMetrics for any other env)."""
    return METRICS.get(env_id, ReturnMetrics)


def metrics_for(env: Any) -> EpisodeMetrics:
    """The registered metric object of the env's id (ReturnMetrics for any other env)."""
    spec = getattr(env, "spec", None) or getattr(env.unwrapped, "spec", None)
    return metrics_class(spec.id if spec is not None else "")()


def summarize(records: list[dict[str, Any]]) -> dict[str, float]:
    """The eval summary of episode records (see the module docstring)."""
    out: dict[str, float] = {"episodes": float(len(records))}
    if not records:
        return out
    keys = [k for k in records[0] if isinstance(records[0][k], (int, float, bool)) and k != "seed"]
    for key in dict.fromkeys(keys + [k for r in records for k in r if k.startswith("reward_terms/")]):
        values = np.array([float(r.get(key, 0.0)) for r in records])
        finite = values[~np.isnan(values)]
        out[key] = float(finite.mean()) if finite.size else math.nan
    returns = np.array([float(r["episode_return"]) for r in records])
    out.update(episode_return_std=float(returns.std()), episode_return_min=float(returns.min()),
               episode_return_max=float(returns.max()))
    return out
