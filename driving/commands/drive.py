"""Drive the lane world with the scripted PD controller: an mp4 of the drive and a camera PNG.

    duckdrive drive                            # large_loop, 300 steps
    duckdrive drive map=town steps=600

Writes drive.mp4, camera.png and summary.json into the Hydra run folder.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import cv2
import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig
from tqdm.contrib.logging import logging_redirect_tqdm

from driving.commands import CONFIG_PATH, apply_map
from driving.commands.help import explained
from driving.experts import ExpertPolicy
from driving.files import write_text
from driving.progress import bar as progress_bar
from driving.training.factory import make_env
from driving.training.metrics import Start
from driving.training.rollout import rollout
from driving.training.video import VideoRecorder

log = logging.getLogger("drive")


@explained("drive")
@hydra.main(config_path=CONFIG_PATH, config_name="drive", version_base="1.3")
def main(cfg: DictConfig) -> None:
    apply_map(cfg)
    out = Path(HydraConfig.get().runtime.output_dir)
    env = make_env(cfg.env, None, cfg.obs, render_mode="rgb_array")
    policy = ExpertPolicy(env, instantiate(cfg.controller))
    video = VideoRecorder(out, fps=int(cfg.video_fps), max_frames=int(cfg.steps) + 1)

    def on_reset(env) -> None:
        cv2.imwrite(str(out / "camera.png"), cv2.cvtColor(env.unwrapped.camera_image(), cv2.COLOR_RGB2BGR))
        video.init(env, "drive")

    with logging_redirect_tqdm(), progress_bar(total=int(cfg.steps), desc="drive", unit="step") as bar:
        episode = rollout(env, policy, Start(int(cfg.seed)), on_reset=on_reset,
                          on_step=lambda env, info, r, ret: (video.record(env), bar.update(1)),
                          max_steps=int(cfg.steps))
    path = video.save()
    summary = {**episode.record(), "map": str(cfg.env.kwargs.map), "video": str(path),
               "camera_png": str(out / "camera.png")}
    write_text(out / "summary.json", json.dumps(summary, indent=2))
    log.info("drove %d steps, %.2f m along the lane, return %.1f -> %s", episode.episode_length,
             summary["lane_distance_m"], episode.episode_return, out)
    env.close()
