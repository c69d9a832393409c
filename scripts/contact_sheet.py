"""A contact sheet (PNG grid) of domain-randomised camera frames of the lane env.

    python scripts/contact_sheet.py [--map loop_obstacles] [--rows 4] [--cols 6]
        [--out docs/randomization_contact_sheet.png]

Row 0 is the training ranges (conf/env/lane_following.yaml kwargs.randomize, with 6
distractors); the last row is the held-out set (held_out_randomize); each column is
a seed (reset(seed=column), from the same start pose on the map's loop). The
first frame of the first row is the unrandomised env, for comparison.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np
import yaml

import driving.envs  # noqa: F401

CONF = Path(__file__).parents[1] / "conf" / "env" / "lane_following.yaml"


def frames(env_kwargs: dict, seeds: range) -> list[np.ndarray]:
    e = gym.make("duckdrive/LaneFollowing-v0", **env_kwargs)
    out = [e.reset(seed=s)[0] for s in seeds]
    e.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default="loop_obstacles")
    ap.add_argument("--rows", type=int, default=4)
    ap.add_argument("--cols", type=int, default=6)
    ap.add_argument("--out", default="docs/randomization_contact_sheet.png")
    args = ap.parse_args()
    cfg = yaml.safe_load(CONF.read_text())
    base = {**cfg["kwargs"], "map": args.map,
            "start_pose": [0.8775 + 0.117, 1.2, math.pi / 2]}  # towards the loop's objects
    train = {**cfg["kwargs"]["randomize"], "enabled": True, "distractors": 6}
    rows = []
    for r in range(args.rows):
        rnd = cfg["held_out_randomize"] if r == args.rows - 1 else train
        seeds = range(r * args.cols, (r + 1) * args.cols)
        row = frames({**base, "randomize": rnd}, seeds)
        if r == 0:
            row[0] = frames(base, range(1))[0]
        rows.append(np.concatenate(row, axis=1))
    sheet = np.concatenate(rows, axis=0)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(args.out, cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    print(f"wrote {args.out}: {sheet.shape[1]} x {sheet.shape[0]}")


if __name__ == "__main__":
    main()
