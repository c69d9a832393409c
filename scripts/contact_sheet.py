"""A contact sheet (PNG grid) of domain-randomised camera frames of the lane env.

    python scripts/contact_sheet.py [map=loop_obstacles] [rows=4] [cols=6]
        [out=docs/randomization_contact_sheet.png]

Rows 0..rows-2 are the training ranges (conf/env/lane_following.yaml kwargs.randomize,
with `distractors` distractors); the last row is the held-out set (held_out_randomize);
each column is a seed (reset(seed=...), from the same start pose on the map's loop). The
first frame of the first row is the unrandomised env, for comparison. Config:
conf/contact_sheet.yaml.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import gymnasium as gym
import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

import driving.envs  # noqa: F401

CONFIG_PATH = str(Path(__file__).resolve().parents[1] / "conf")


def frames(env_kwargs: dict, seeds: range) -> list[np.ndarray]:
    e = gym.make("duckdrive/LaneFollowing-v0", **env_kwargs)
    out = [e.reset(seed=s)[0] for s in seeds]
    e.close()
    return out


def sheet(cfg: DictConfig) -> np.ndarray:
    kwargs = OmegaConf.to_container(cfg.env.kwargs, resolve=True)
    base = {**kwargs, "map": str(cfg.map), "start_pose": [float(v) for v in cfg.start_pose]}
    train = {**kwargs["randomize"], "enabled": True, "distractors": int(cfg.distractors)}
    held_out = OmegaConf.to_container(cfg.env.held_out_randomize, resolve=True)
    rows, cols = int(cfg.rows), int(cfg.cols)
    out = []
    for r in range(rows):
        rnd = held_out if r == rows - 1 else train
        row = frames({**base, "randomize": rnd}, range(r * cols, (r + 1) * cols))
        if r == 0:
            row[0] = frames(base, range(1))[0]
        out.append(np.concatenate(row, axis=1))
    return np.concatenate(out, axis=0)


@hydra.main(config_path=CONFIG_PATH, config_name="contact_sheet", version_base="1.3")
def main(cfg: DictConfig) -> None:
    image = sheet(cfg)
    path = Path(str(cfg.out))
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    print(f"wrote {path}: {image.shape[1]} x {image.shape[0]}")


if __name__ == "__main__":
    main()
