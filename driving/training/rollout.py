"""THE episode loop: training's evaluation, scripts/evaluate.py, render_video, drive and the
report all run episodes through `rollout`, and all report them in one schema (metrics.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from driving.training.metrics import EpisodeMetrics, Start, metrics_for, summarize

Policy = Callable[[np.ndarray], np.ndarray]
OnStep = Callable[[Any, dict, float, float], None]
"""on_step(env, info, reward, episode_return so far): videos, overlays."""


@dataclass
class Episode:
    episode_return: float = 0.0
    episode_length: int = 0
    terminated: bool = False
    truncated: bool = False
    reward_terms: dict[str, float] = field(default_factory=dict)
    metrics: dict[str, float] = field(default_factory=dict)
    seed: int | None = None

    def record(self) -> dict[str, Any]:
        """The episode as one flat record of the eval schema."""
        return {"episode_return": self.episode_return, "episode_length": self.episode_length,
                "terminated": float(self.terminated), "truncated": float(self.truncated),
                **self.metrics, **{f"reward_terms/{k}": v for k, v in self.reward_terms.items()},
                "seed": self.seed}


def rollout(env: Any, policy: Policy, start: Start | None = None,
            metrics: EpisodeMetrics | None = None, on_step: OnStep | None = None,
            on_reset: Callable[[Any], None] | None = None, max_steps: int | None = None) -> Episode:
    """One episode of `policy` from `start`; `policy.reset()` (if any) after the env's reset."""
    start = start or Start(0)
    metrics = metrics or metrics_for(env)
    obs, info = env.reset(seed=start.seed, options=start.options or None)
    if on_reset is not None:
        on_reset(env)
    if hasattr(policy, "reset"):
        policy.reset()
    metrics.begin(env, info)
    episode = Episode(seed=start.seed)
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        truncated = truncated or (max_steps is not None and episode.episode_length + 1 >= max_steps)
        done = terminated or truncated
        episode.episode_return += float(reward)
        episode.episode_length += 1
        for name, value in (info.get("reward_terms") or {}).items():
            episode.reward_terms[name] = episode.reward_terms.get(name, 0.0) + float(value)
        metrics.step(env, info)
        if on_step is not None:
            on_step(env, info, float(reward), episode.episode_return)
    episode.terminated, episode.truncated = bool(terminated), bool(truncated)
    episode.metrics = metrics.end(env, info, bool(terminated))
    return episode


def evaluate(env: Any, policy: Policy, episodes: int, seed: int,
             on_episode: Callable[[int], tuple[OnStep | None, Callable | None]] | None = None,
             starts: list[Start] | None = None, progress: str | None = None
             ) -> tuple[dict[str, float], list[dict[str, Any]]]:
    """`episodes` episodes from the env's seeded starts: (summary, per-episode records).

    on_episode(k) may return (on_step, on_reset) callbacks for episode k (videos).
    progress: a label for a progress bar over the episodes (None: no bar; 20 episodes of
    1000 rendered steps take minutes).
    """
    from tqdm.contrib.logging import logging_redirect_tqdm

    from driving.progress import bar as progress_bar

    metrics = metrics_for(env)
    starts = starts if starts is not None else metrics.starts(env, int(episodes), int(seed))
    records = []
    with logging_redirect_tqdm(), progress_bar(starts, desc=progress, unit="episode", leave=False,
                                       disable=progress is None, dynamic_ncols=True) as bar:
        for k, start in enumerate(bar):
            on_step, on_reset = on_episode(k) if on_episode is not None else (None, None)
            records.append(rollout(env, policy, start, metrics, on_step, on_reset).record())
    return summarize(records), records
