"""Evaluation videos: the camera beside a top-down map with the trajectory, and an overlay.

    python scripts/render_video.py checkpoint=/abs/run/checkpoints/latest.pt episodes=3
    python scripts/render_video.py checkpoint=controller map=town

One H.264 mp4 per episode (camera | top-down, speed, lane distance, reward and
each reward term written on the frame), a short GIF of the first episode, and a
metrics.json with the driving metrics of every episode.
"""

from __future__ import annotations

import json
import logging
from dataclasses import asdict
from pathlib import Path

import cv2
import hydra
import imageio.v2 as imageio
import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from driving import checkpoint as ckpt
from driving.envs.factory import make_env
from driving.evaluate import ControllerPolicy, run_episode, start_poses

log = logging.getLogger("render_video")


def load_policy(cfg: DictConfig):
    """(env config, obs config, reward config, policy factory) from a checkpoint or the expert."""
    if cfg.checkpoint == "controller":
        controller = instantiate(cfg.controller)
        return cfg.env, cfg.obs, cfg.reward, lambda env: ControllerPolicy(env, controller)
    state = ckpt.load(cfg.checkpoint)
    run_cfg = OmegaConf.create(state["config"])
    agent = instantiate(run_cfg.algo, _convert_="all")
    agent.load_state_dict(state["agent"])
    return run_cfg.env, run_cfg.obs, run_cfg.get("reward"), lambda env: (lambda obs: agent.act(obs, explore=False))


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
    env_cfg, obs_cfg, reward_cfg, make_policy = load_policy(cfg)
    env_cfg = OmegaConf.create(OmegaConf.to_container(env_cfg, resolve=True))
    if cfg.map is not None:
        env_cfg.kwargs.map = cfg.map
    env = make_env(env_cfg, reward_cfg, obs_cfg, render_mode="rgb_array")
    policy = make_policy(env)
    poses = start_poses(env, int(cfg.episodes), int(cfg.seed) + 10_000)
    results = []
    for k, pose in enumerate(poses):
        path = out / f"episode_{k:02d}.mp4"
        writer = imageio.get_writer(path, fps=int(cfg.fps), codec="libx264", macro_block_size=2,
                                    pixelformat="yuv420p")
        gif_frames: list[np.ndarray] = []
        total = {"r": 0.0}

        def on_step(env, info, reward, writer=writer, gif_frames=gif_frames, k=k, total=total):
            total["r"] += float(reward)
            frame = overlay(env.render(), info, float(reward), total["r"])
            writer.append_data(frame)
            if k == 0 and cfg.gif and len(gif_frames) < int(cfg.gif_frames) and info["step"] % 2 == 0:
                s = float(cfg.gif_scale)
                gif_frames.append(cv2.resize(frame, None, fx=s, fy=s, interpolation=cv2.INTER_AREA))

        metrics = run_episode(env, policy, pose, int(cfg.seed) + k, on_step)
        writer.close()
        results.append(asdict(metrics))
        log.info("episode %d: %d steps, reward %.1f, %.2f m along the lane, %d laps -> %s",
                 k, metrics.steps, metrics.reward, metrics.lane_distance_m, metrics.laps, path)
        if gif_frames:
            imageio.mimsave(out / "episode_00.gif", gif_frames, duration=1000 * 2 / int(cfg.fps), loop=0)
    ckpt.write_text(out / "metrics.json",
                    json.dumps({"checkpoint": str(cfg.checkpoint), "episodes": results}, indent=2))
    env.close()


if __name__ == "__main__":
    main()
