"""Evaluation videos: the camera beside a top-down map with the trajectory, and an overlay.

    python scripts/render_video.py checkpoint=RUN_DIR episodes=3      (best.pt, else latest.pt)
    python scripts/render_video.py checkpoint=controller map=town

One H.264 mp4 per episode (camera | top-down, speed, lane distance, reward and
each reward term written on the frame), a short GIF of the first episode, and a
metrics.json with the driving metrics of every episode.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import cv2
import hydra
import imageio.v2 as imageio
import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig

from driving.experts import ExpertPolicy
from driving.files import write_text
from driving.training.factory import load_policy, make_env, plain
from driving.training.rollout import evaluate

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


class EpisodeVideo:
    """One H.264 mp4 per episode with the overlay, and a GIF of the first."""

    def __init__(self, cfg: DictConfig, out: Path):
        self.cfg, self.out = cfg, out
        self.writer, self.gif = None, []

    def begin(self, k: int):
        self.close()
        cfg = self.cfg
        self.writer = imageio.get_writer(self.out / f"episode_{k:02d}.mp4", fps=int(cfg.fps),
                                         codec="libx264", macro_block_size=2, pixelformat="yuv420p")

        def on_step(env, info, reward, total):
            frame = overlay(env.render(), info, reward, total)
            self.writer.append_data(frame)
            if k == 0 and cfg.gif and len(self.gif) < int(cfg.gif_frames) and info["step"] % 2 == 0:
                s = float(cfg.gif_scale)
                self.gif.append(cv2.resize(frame, None, fx=s, fy=s, interpolation=cv2.INTER_AREA))

        return on_step, None

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None
        if self.gif:
            imageio.mimsave(self.out / "episode_00.gif", self.gif,
                            duration=1000 * 2 / int(self.cfg.fps), loop=0)
            self.gif = []


def overlay(frame: np.ndarray, info: dict, reward: float, total: float) -> np.ndarray:
    """The env's frame with a text panel below it."""
    lines = [f"step {info['step']:4d}  v {info['v']:+.2f} m/s  omega {info['omega']:+.2f} rad/s",
             f"lane dist {info['lane_dist']:+.3f} m  angle {np.degrees(info['lane_angle']):+.0f} deg"
             f"  progress {info['lane_progress_total']:.2f} m",
             f"reward {reward:+.2f}  return {total:+.1f}"]
    terms = info.get("reward_terms") or {}
    lines.append("  ".join(f"{k} {v:+.2f}" for k, v in terms.items()))
    panel = np.zeros((18 * len(lines) + 8, frame.shape[1], 3), np.uint8)
    for k, text in enumerate(lines):
        cv2.putText(panel, text, (6, 18 * (k + 1)), cv2.FONT_HERSHEY_SIMPLEX, 0.42,
                    (235, 235, 235), 1, cv2.LINE_AA)
    out = np.concatenate([frame, panel], axis=0)
    h, w = out.shape[:2]
    return np.ascontiguousarray(out[: h - h % 2, : w - w % 2])


@hydra.main(config_path="../conf", config_name="render_video", version_base="1.3")
def main(cfg: DictConfig) -> None:
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    policy, env = policy_and_env(cfg)
    video = EpisodeVideo(cfg, out)
    try:
        summary, records = evaluate(env, policy, int(cfg.episodes), int(cfg.seed), video.begin)
    finally:
        video.close()
        env.close()
    for k, r in enumerate(records):
        log.info("episode %d: %d steps, return %.1f, %.2f m along the lane, %d laps", k,
                 r["episode_length"], r["episode_return"], r.get("lane_distance_m", 0.0),
                 r.get("laps", 0))
    write_text(out / "metrics.json", json.dumps(
        {"checkpoint": str(cfg.checkpoint), "summary": summary, "episodes": records}, indent=2))


if __name__ == "__main__":
    main()
