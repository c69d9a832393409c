"""Episode metrics per env, and the one eval schema they all report in.

A metric object follows one episode (`begin`, `step`, `end`) and says where
evaluation episodes start (`starts`). Objects are registered per env id, so the
evaluator never guesses an env's kind from its attributes.

The eval schema (eval.jsonl, results.json, compare_runs): every episode is a
flat record with

    episode_return, episode_length  the same names in every env
    terminated, truncated           0/1
    success                         0/1: lane: a lap without termination; navigation:
                                    the goal reached; other envs: not terminated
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

from driving.world.lanes import DirectionOfTravel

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


class LaneMetrics:
    """How well the robot drives, not just its reward: the paper's spinning policy scores
    well on reward and zero here.

    lane_distance_m (metres along the lane the robot faces), clean_lane_distance_m (the same, 0
    for an episode that terminated: the best-checkpoint criterion before 2026-12-18),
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
    """

    criterion = "clean_net_lane_distance_m"
    previous_criterion = "clean_lane_distance_m"
    """The default before 2026-12-18, by which a run saved with `eval.criterion: null` kept its
    best.pt (a circling policy scored there: one DrQ seed's circles at 15,000 steps, 25.5 lane
    metres and 3.8 net, became its best.pt); a resume of such a run is told to name it."""
    KEYS = ("success", "lane_distance_m", "clean_lane_distance_m", "centred_lane_distance_m",
            "net_lane_distance_m", "clean_net_lane_distance_m", "path_length_m", "tiles_visited",
            "laps", "mean_abs_lateral_m",
            "median_abs_lateral_m", "mean_abs_heading_rad", "median_abs_heading_rad",
            "off_lane_steps", "collided", "off_road", "mean_abs_omega",
            "net_displacement_per_step_m", "survival_time_s")
    CENTRE_TOLERANCE_M = 0.1
    """|lateral| at which a step's progress stops counting for centred_lane_distance_m
    (about the half-width of a Duckietown lane)."""

    def starts(self, env: Any, n: int, seed: int) -> list[Start]:
        """n start poses for the env's map, the same for every policy evaluated with this seed.

        An env with a fixed start (env.kwargs.start_pose, or the map's start_pose) is evaluated
        from it: the pose it trained from, in every episode."""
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
        self.travel = DirectionOfTravel(env.unwrapped.geometry, self.start_xy,
                                        float(info.get("heading", 0.0)))

    def step(self, env: Any, info: dict) -> None:
        self.steps += 1
        self.lane_m += float(info["progress"])
        xy = np.array([info["x"], info["y"]])
        self.path_m += float(np.linalg.norm(xy - self.prev_xy))
        self.directed_m += self.travel.step(self.prev_xy, xy, float(info.get("heading", 0.0)))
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
                self.since_lap = set()
                self.mark_lane_m, self.mark_directed_m = self.lane_m, self.directed_m
            else:
                self.since_lap.add(tile)
        self.prev_tile = tile

    def end(self, env: Any, info: dict, terminated: bool) -> dict[str, float]:
        def stat(values: list[float], fn) -> float:
            return float(fn(values)) if values else 0.0

        return {
            "success": float(self.laps >= 1 and not terminated),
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
            "survival_time_s": self.steps * float(info["dt"]),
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
