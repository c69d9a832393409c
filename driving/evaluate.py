"""Evaluate a fixed policy on fixed start poses: reward *and* how well the robot drives.

Reward alone hides the failure the paper reports (a high-reward policy that
spins in place at the lane centre). The metrics here expose it: distance along
the lane, tiles visited, laps, lateral and heading error, time off the lane,
collisions, and a spinning measure (mean |omega| against net displacement).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

Policy = Callable[[np.ndarray], np.ndarray]


@dataclass
class EpisodeMetrics:
    reward: float = 0.0
    steps: int = 0
    survival_time_s: float = 0.0
    lane_distance_m: float = 0.0
    """Net metres along the lane direction (negative: driving backwards)."""
    path_length_m: float = 0.0
    tiles_visited: int = 0
    laps: int = 0
    mean_abs_lateral_m: float = 0.0
    median_abs_lateral_m: float = 0.0
    mean_abs_heading_rad: float = 0.0
    median_abs_heading_rad: float = 0.0
    off_lane_steps: int = 0
    collided: bool = False
    off_road: bool = False
    mean_abs_omega: float = 0.0
    net_displacement_per_step_m: float = 0.0
    reward_terms: dict = field(default_factory=dict)


@dataclass
class EvalResult:
    episodes: list[EpisodeMetrics]

    def summary(self) -> dict[str, float]:
        """Mean and median of every numeric metric over episodes (flat dict)."""
        out: dict[str, float] = {"episodes": len(self.episodes)}
        if not self.episodes:
            return out
        rows = [asdict(e) for e in self.episodes]
        for key, value in rows[0].items():
            if isinstance(value, dict):
                for term in value:
                    vals = np.array([r[key].get(term, 0.0) for r in rows], dtype=np.float64)
                    out[f"term/{term}/mean"] = float(vals.mean())
                continue
            vals = np.array([float(r[key]) for r in rows])
            out[f"{key}/mean"] = float(vals.mean())
            out[f"{key}/median"] = float(np.median(vals))
        return out


def lap_min_tiles(n_drivable: int) -> int:
    """Distinct tiles a lap must cover before the start tile counts again."""
    return max(3, math.ceil(0.5 * n_drivable))


def start_poses(env, n: int, seed: int) -> list[tuple[float, float, float]]:
    """n start poses for env's map, the same for every policy evaluated with this seed."""
    rng = np.random.default_rng(seed)
    return [env.unwrapped.sample_pose(rng) for _ in range(n)]


def run_episode(env, policy: Policy, pose, seed: int, on_step=None, on_reset=None) -> EpisodeMetrics:
    """One episode from `pose`; `on_reset()` runs after the reset and `on_step(env, info,
    reward)` after each step (videos)."""
    obs, info = env.reset(seed=seed, options={"pose": pose})
    if on_reset is not None:
        on_reset()
    if hasattr(policy, "reset"):
        policy.reset()
    base = env.unwrapped
    n_drivable = len(base.map.drivable_tiles())
    need = lap_min_tiles(n_drivable)
    start_xy = np.array([info["x"], info["y"]])
    start_tile = info["tile"]
    m = EpisodeMetrics()
    lateral, heading_err, omegas = [], [], []
    visited = {start_tile}
    since_lap: set = set()
    prev_xy = start_xy.copy()
    prev_tile = start_tile
    terms: dict[str, float] = {}
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        done = terminated or truncated
        m.reward += float(reward)
        m.steps += 1
        for k, v in info.get("reward_terms", {}).items():
            terms[k] = terms.get(k, 0.0) + float(v)
        m.lane_distance_m += float(info["progress"])
        xy = np.array([info["x"], info["y"]])
        m.path_length_m += float(np.linalg.norm(xy - prev_xy))
        prev_xy = xy
        omegas.append(abs(float(info["omega"])))
        if info["on_lane"]:
            lateral.append(abs(float(info["lane_dist"])))
            heading_err.append(abs(float(info["lane_angle"])))
        else:
            m.off_lane_steps += 1
        tile = info["tile"]
        if tile is not None and tile != prev_tile:
            visited.add(tile)
            if tile == start_tile:
                if len(since_lap) >= need and m.lane_distance_m > 0:
                    m.laps += 1
                since_lap = set()
            else:
                since_lap.add(tile)
        prev_tile = tile
        if on_step is not None:
            on_step(env, info, reward)
    m.collided, m.off_road = bool(info["collided"]), bool(info["off_road"])
    m.survival_time_s = m.steps * float(info["dt"])
    m.tiles_visited = len(visited - {None})
    if lateral:
        m.mean_abs_lateral_m, m.median_abs_lateral_m = float(np.mean(lateral)), float(np.median(lateral))
        m.mean_abs_heading_rad = float(np.mean(heading_err))
        m.median_abs_heading_rad = float(np.median(heading_err))
    m.mean_abs_omega = float(np.mean(omegas)) if omegas else 0.0
    m.net_displacement_per_step_m = float(np.linalg.norm(prev_xy - start_xy)) / max(1, m.steps)
    m.reward_terms = terms
    return m


def evaluate(env, policy: Policy, episodes: int = 5, seed: int = 0, poses=None,
             on_step=None, on_episode_start=None) -> EvalResult:
    """Deterministic policy on `episodes` fixed start poses (seeded)."""
    poses = poses if poses is not None else start_poses(env, episodes, seed)
    results = []
    for k, pose in enumerate(poses[:episodes]):
        start = (lambda k=k: on_episode_start(k)) if on_episode_start is not None else None
        results.append(run_episode(env, policy, pose, seed + k, on_step, start))
    return EvalResult(results)


class ControllerPolicy:
    """A scripted controller (it reads the env's lane pose) as a Policy."""

    def __init__(self, env, controller):
        self.env, self.controller = env, controller

    def reset(self) -> None:
        self.controller.reset()

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.controller.act(self.env)
