"""Evaluation videos: the camera beside a top-down map with the trajectory, and an overlay.

    duckdrive render checkpoint=RUN_DIR episodes=3      (best.pt, else latest.pt)
    duckdrive render checkpoint=controller map=town

One H.264 mp4 per episode (camera | top-down, speed, lane distance, reward and
each reward term written on the frame), a per-step trace PNG per episode (lateral and
heading error, v, omega against time), a short GIF of the first episode, and a
metrics.json with the driving metrics of every episode.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import hydra
from hydra.utils import instantiate
from omegaconf import DictConfig

from driving.analysis.trace import EpisodeTrace
from driving.commands import CONFIG_PATH, set_torch_threads
from driving.commands.help import explained
from driving.experts import ExpertPolicy
from driving.files import write_text
from driving.training.factory import load_policy, make_env, plain
from driving.training.rollout import evaluate
from driving.training.video import EpisodeVideo

log = logging.getLogger("render_video")


def policy_and_env(cfg: DictConfig):
    """(policy, env): a trained run's agent on its own env, or the PD expert on cfg.env."""
    overrides = {"map": cfg.map} if cfg.map is not None else {}
    if cfg.checkpoint == "controller":
        env_cfg = plain(cfg.env)
        env_cfg["kwargs"] = {**env_cfg.get("kwargs", {}), **overrides}
        env = make_env(env_cfg, cfg.reward, cfg.obs, render_mode="rgb_array")
        return ExpertPolicy(env, instantiate(cfg.controller)), env
    policy = load_policy(cfg.checkpoint)
    return policy, policy.make_env("rgb_array", **overrides)


@explained("render")
@hydra.main(config_path=CONFIG_PATH, config_name="render_video", version_base="1.3")
def main(cfg: DictConfig) -> None:
    set_torch_threads(cfg.get("num_threads"), "conf/render_video.yaml")
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    policy, env = policy_and_env(cfg)
    video = EpisodeVideo(out, int(cfg.fps), int(cfg.gif_frames) if cfg.gif else 0,
                         float(cfg.gif_scale), int(cfg.get("gif_every", 2)))
    traces: list[EpisodeTrace] = []

    def on_episode(k: int):
        """The video's frames and the per-step trace of episode k."""
        write_step, _ = video.begin(k)
        traces.append(EpisodeTrace())

        def on_step(env, info, reward, total):
            write_step(env, info, reward, total)
            traces[-1].on_step(env, info, reward, total)

        return on_step, None

    try:
        summary, records = evaluate(env, policy, int(cfg.episodes), int(cfg.seed), on_episode,
                                    progress="render")
    except BaseException:
        video.close(discard=True)  # the failed episode's part file goes, not under its name
        raise
    finally:
        video.close()
        env.close()
    for k, trace in enumerate(traces):
        trace.save(out / f"episode_{k:02d}_trace.png", f"{cfg.checkpoint}: episode {k}")
    for k, r in enumerate(records):
        log.info("episode %d: %d steps, return %.1f, %.2f m along the lane, %d laps", k,
                 r["episode_length"], r["episode_return"], r.get("lane_distance_m", 0.0),
                 r.get("laps", 0))
    write_text(out / "metrics.json", json.dumps(
        {"checkpoint": str(cfg.checkpoint), "summary": summary, "episodes": records}, indent=2))
