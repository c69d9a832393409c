"""Evaluate a saved run or a scripted policy: the body of scripts/evaluate.py."""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

from hydra.utils import instantiate
from omegaconf import DictConfig

from driving.experts import DriveStraight, ExpertPolicy, GreedyGoalSeeker, RandomActions
from driving.files import write_text
from driving.training.factory import load_policy, make_env, plain, resolve_checkpoint
from driving.training.rollout import evaluate
from driving.training.video import VideoRecorder

log = logging.getLogger(__name__)
TABLE_KEYS = ("success", "episode_return", "episode_length", "terminated", "lane_distance_m", "laps",
              "mean_abs_lateral_m", "mean_abs_omega", "reached_goal", "collided", "timed_out",
              "path_ratio")


def markdown_row_table(rows: dict[str, dict[str, float]]) -> str:
    """A Markdown table of eval summaries, one row each, the schema keys they hold."""
    keys = [k for k in TABLE_KEYS if any(k in s for s in rows.values())]
    lines = ["| policy | episodes | " + " | ".join(keys) + " |", "|---" * (len(keys) + 2) + "|"]
    for name, s in rows.items():
        cells = [f"{s.get(k, float('nan')):.3g}" for k in keys]
        lines.append(f"| {name} | {int(s['episodes'])} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _policy_and_env(cfg: DictConfig) -> tuple[Any, Any, str, str | None]:
    """(policy, env, name, the checkpoint file evaluated or None for an expert)."""
    kind = str(cfg.policy)
    if kind == "agent":
        if not cfg.run:
            raise ValueError("evaluate: policy=agent needs run=RUN_DIR (or a checkpoint file)")
        path = resolve_checkpoint(cfg.run, str(cfg.checkpoint))
        policy = load_policy(path)
        overrides = {**plain(cfg.get("env_kwargs")), **({"map": cfg.map} if cfg.map else {})}
        env = policy.make_env("rgb_array", cfg.max_episode_steps, **overrides)
        return policy, env, str(cfg.name or Path(cfg.run).name), str(path)
    env_cfg = plain(cfg.env)
    if cfg.max_episode_steps is not None:
        env_cfg["max_episode_steps"] = int(cfg.max_episode_steps)
    env_cfg["kwargs"] = {**env_cfg.get("kwargs", {}), **plain(cfg.get("env_kwargs"))}
    if cfg.map:
        env_cfg["kwargs"]["map"] = cfg.map
    env = make_env(env_cfg, cfg.get("reward"), cfg.obs, render_mode="rgb_array")
    # straight runs at the PD expert's speed: the two rows differ by the steering alone
    experts = {"expert": lambda: instantiate(cfg.expert), "greedy": GreedyGoalSeeker,
               "straight": lambda: DriveStraight(float(cfg.expert.speed)),
               "random": lambda: RandomActions(int(cfg.seed))}
    if kind not in experts:
        raise ValueError(f"evaluate: policy={kind!r} is not agent, {', '.join(experts)}")
    return ExpertPolicy(env, experts[kind]()), env, str(cfg.name or kind), None


def evaluate_policy(cfg: DictConfig, out: Path) -> dict[str, float]:
    """Run cfg.episodes seeded episodes; write eval.json, eval.md and videos/ into `out`."""
    policy, env, name, checkpoint_file = _policy_and_env(cfg)
    video = VideoRecorder(out / "videos", fps=30, max_frames=1000)

    def on_episode(k: int):
        if k >= int(cfg.video_episodes):
            return None, None
        return (lambda env, info, r, ret: video.record(env),
                lambda env: video.init(env, f"episode_{k:02d}"))

    try:
        summary, records = evaluate(env, policy, int(cfg.episodes), int(cfg.seed), on_episode,
                                    progress="evaluate")
        video.save()
    finally:
        env.close()
    result = {"name": name, "checkpoint": checkpoint_file, "summary": summary, "episodes": records}
    write_text(out / "eval.json", json.dumps(result, indent=1, default=float))
    table = markdown_row_table({name: summary})
    write_text(out / "eval.md", table + "\n")
    log.info("%s over %d episodes: success %.0f%%, return %.1f -> %s", name, len(records),
             100 * summary["success"], summary["episode_return"], out)
    print(table)
    return summary
