"""Drive the lane world with the scripted PD controller: an mp4 of the drive and a camera PNG.

    python scripts/drive.py                       # large_loop, 300 steps
    python scripts/drive.py env.kwargs.map=town steps=600
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import cv2
import hydra
import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig
from tqdm.auto import tqdm
from tqdm.contrib.logging import logging_redirect_tqdm

from driving.checkpoint import write_text
from driving.envs.factory import make_env
from driving.video import VideoRecorder

log = logging.getLogger("drive")


@hydra.main(config_path="../conf", config_name="drive", version_base="1.3")
def main(cfg: DictConfig) -> None:
    out = Path(HydraConfig.get().runtime.output_dir)
    env = make_env(cfg.env, None, cfg.obs, render_mode="rgb_array")
    controller = instantiate(cfg.controller)
    obs, info = env.reset(seed=int(cfg.seed))
    cv2.imwrite(str(out / "camera.png"), cv2.cvtColor(obs, cv2.COLOR_RGB2BGR))
    video = VideoRecorder(out, fps=int(cfg.video_fps), max_frames=int(cfg.steps) + 1)
    video.init(env, "drive")
    total, dists, steps = 0.0, [], 0
    with logging_redirect_tqdm():
        for steps in tqdm(range(1, int(cfg.steps) + 1), desc="drive", unit="step"):  # noqa: B007
            obs, reward, terminated, truncated, info = env.step(controller.act(env))
            video.record(env)
            total += reward
            dists.append(abs(info["lane_dist"]))
            if terminated or truncated:
                break
    path = video.save()
    summary = {"steps": steps, "return": total, "lane_progress_m": info["lane_progress_total"],
               "mean_abs_lane_dist_m": float(np.mean(dists)), "terminated": bool(terminated),
               "collided": bool(info["collided"]), "off_road": bool(info["off_road"]),
               "map": str(cfg.env.kwargs.map), "video": str(path), "camera_png": str(out / "camera.png")}
    write_text(out / "summary.json", json.dumps(summary, indent=2))
    log.info("drove %d steps, %.2f m along the lane, return %.1f -> %s", steps,
             summary["lane_progress_m"], total, out)
    env.close()


if __name__ == "__main__":
    main()
