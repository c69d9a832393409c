"""Goal-navigation evaluation over a fixed set of seeded scenarios.

A scenario is a reset seed: with the env's config fixed, the seed fixes the
obstacle layout, the start and the goal (and the sensor noise), so every policy
evaluated on the same seeds meets the same arenas. Evaluation envs run without
the goal-distance curriculum (the full `goal_distance` range).

Metrics, over scenarios: goal rate, collision rate, time-out rate (the three add
up to 1), path length over the straight-line distance from the start to the goal
region (the start-goal distance minus the goal radius, since an episode ends on
entering that radius; episodes that reached the goal, 1 is a straight drive), and
the mean time to the goal in simulated seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

Policy = Callable[[np.ndarray], np.ndarray]
OUTCOMES = ("goal", "collision", "timeout")


def scenario_seeds(n: int, base: int = 1_000_000) -> list[int]:
    """The n reset seeds of the evaluation scenarios (apart from training's seeds)."""
    return [base + k for k in range(int(n))]


@dataclass
class NavEpisode:
    seed: int
    outcome: str
    """goal, collision or timeout."""
    steps: int
    time_s: float
    episode_return: float
    path_length_m: float
    straight_line_m: float
    """Straight-line distance from the start to the goal region (start-goal distance minus
    the goal radius): the shortest path an episode that reaches the goal can have."""

    @property
    def path_ratio(self) -> float:
        return self.path_length_m / self.straight_line_m if self.straight_line_m > 0 else math.nan


@dataclass
class NavEvalResult:
    episodes: list[NavEpisode]

    def rate(self, outcome: str) -> float:
        if not self.episodes:
            return math.nan
        return sum(e.outcome == outcome for e in self.episodes) / len(self.episodes)

    def summary(self) -> dict[str, float]:
        goals = [e for e in self.episodes if e.outcome == "goal"]

        def mean(xs) -> float:
            return float(np.mean(xs)) if len(xs) else math.nan

        return {
            "scenarios": len(self.episodes),
            "goal_rate": self.rate("goal"),
            "collision_rate": self.rate("collision"),
            "timeout_rate": self.rate("timeout"),
            "path_ratio": mean([e.path_ratio for e in goals]),
            "time_to_goal_s": mean([e.time_s for e in goals]),
            "episode_return": mean([e.episode_return for e in self.episodes]),
            "episode_length": mean([e.steps for e in self.episodes]),
        }

    def as_records(self) -> list[dict[str, Any]]:
        return [{**asdict(e), "path_ratio": e.path_ratio} for e in self.episodes]


def markdown_table(rows: dict[str, dict[str, float]]) -> str:
    """One row per named summary: goal / collision / time-out rates, path ratio, time to goal."""
    lines = ["| run | scenarios | goal rate | collision rate | time-out rate | path / straight line "
             "| time to goal (s) | mean return |", "|---|---|---|---|---|---|---|---|"]
    for name, s in rows.items():
        lines.append(f"| {name} | {s['scenarios']} | {s['goal_rate']:.0%} | {s['collision_rate']:.0%} "
                     f"| {s['timeout_rate']:.0%} | {s['path_ratio']:.2f} | {s['time_to_goal_s']:.1f} "
                     f"| {s['episode_return']:.1f} |")
    return "\n".join(lines)


def run_scenario(env, policy: Policy, seed: int, on_step: Callable | None = None) -> NavEpisode:
    """One episode from reset(seed=seed); `on_step(env)` after each step (videos)."""
    obs, info = env.reset(seed=seed)
    straight = max(0.0, float(info["start_goal_distance"]) - float(env.unwrapped.goal_radius))
    total, steps = 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        steps += 1
        if on_step is not None:
            on_step(env)
    if info.get("reached_goal"):
        outcome = "goal"
    elif info.get("collided"):
        outcome = "collision"
    else:
        outcome = "timeout"
    dt = float(env.unwrapped.dt)
    return NavEpisode(int(seed), outcome, steps, steps * dt, total, float(info["path_length"]),
                      straight)


def evaluate_navigation(env, policy: Policy, seeds: list[int], video=None, video_episodes: int = 0,
                        video_name: str = "nav") -> NavEvalResult:
    """Every scenario once; the first `video_episodes` go to `video` (a VideoRecorder) as clips."""
    episodes = []
    for k, seed in enumerate(seeds):
        record = video is not None and k < video_episodes
        if record:
            env.reset(seed=seed)
            video.init(env, f"{video_name}_{k:02d}_seed{seed}")
        episodes.append(run_scenario(env, policy, seed,
                                     on_step=video.record if record else None))
        if record:
            video.save()
    return NavEvalResult(episodes)


def agent_policy(agent) -> Policy:
    """The agent's deterministic action (no exploration noise)."""
    return lambda obs: agent.act(obs, explore=False)


def make_eval_env(env_cfg: Any, reward_cfg: Any = None, render_mode: str | None = None):
    """The training env's config without the curriculum (the full goal distance range)."""
    from omegaconf import OmegaConf

    from driving.envs.factory import make_env

    node = OmegaConf.to_container(env_cfg, resolve=True) if OmegaConf.is_config(env_cfg) \
        else dict(env_cfg)
    node["kwargs"] = {**(node.get("kwargs") or {}), "curriculum_steps": 0}
    return make_env(node, reward_cfg, {"kind": "vector"}, render_mode=render_mode)


def greedy_policy(env) -> Policy:
    """A baseline that turns toward the goal and drives, blind to obstacles."""
    base = env.unwrapped

    def act(obs: np.ndarray) -> np.ndarray:
        _, angle = base._goal_polar()
        turn = float(np.clip(2.0 * angle, -1.0, 1.0))
        if base.action_mode == "gas_turning":  # left = gas + turning: + turns clockwise
            return np.array([0.6 * (1 - abs(turn)), -0.5 * turn], np.float32)
        return np.array([1.0 - 2.0 * abs(turn), turn], np.float32)

    return act


def random_policy(env, seed: int = 0) -> Policy:
    """Uniform random actions (the floor of the table)."""
    space = env.action_space
    rng = np.random.default_rng(seed)
    return lambda obs: rng.uniform(space.low, space.high).astype(np.float32)


def plot_curves(eval_logs: dict[str, str], out_png: str, title: str = "") -> None:
    """Goal and collision rates against training steps, one line pair per run's eval.jsonl.

    Only the learning-curve evaluations are drawn (those with the run's first
    scenario count); the final, larger evaluation is the table's.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from driving.logger import read_jsonl

    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=120)
    for k, (name, path) in enumerate(eval_logs.items()):
        rows = read_jsonl(path)
        if not rows:
            continue
        rows = [r for r in rows if r["scenarios"] == rows[0]["scenarios"]]
        steps = [r["step"] for r in rows]
        colour = f"C{k}"
        ax.plot(steps, [r["goal_rate"] for r in rows], "-o", color=colour, ms=3,
                label=f"{name}: goal")
        ax.plot(steps, [r["collision_rate"] for r in rows], "--x", color=colour, ms=3,
                label=f"{name}: collision")
    ax.set_xlabel("environment steps (all robots)")
    ax.set_ylabel(f"rate over {rows[0]['scenarios'] if rows else '?'} scenarios")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
