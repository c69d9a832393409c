"""What each sim-to-real knob costs per env step: 120 x 160, EGL, one core, JSON out.

    python scripts/benchmark.py sim2real [steps=200] [out=PATH]
    python -m driving.analysis.bench_sim2real [--steps 200] [--out PATH]

Each knob runs alone (the others off) in one spawned worker pinned to one core
with LP_NUM_THREADS=1 (llvmpipe otherwise spreads a render over every core), and
the baseline (every knob off) runs again right before it, so each figure is a
difference of two measurements taken seconds apart on this shared machine. Every
figure carries /proc/loadavg read right after it (and the baseline's, read after
the baseline, right before it).
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import sys
import time

import numpy as np

from driving.analysis.machine import loadavg

RANGES_OFF = ("light_azimuth_deg", "light_elevation_deg", "light_intensity", "light_colour",
              "ground_tint", "ground_colour_jitter", "texture_noise_std", "object_colour",
              "camera_height", "camera_tilt_deg", "camera_fov_deg", "camera_forward",
              "camera_lateral", "exposure", "blur_sigma", "noise_std")


def _alone(**on) -> dict:
    return {"randomize": {**dict.fromkeys(RANGES_OFF), "enabled": True, **on}}


KNOBS = {
    "light_direction": _alone(light_azimuth_deg=[0, 360], light_elevation_deg=[35, 90]),
    "light_colour_intensity": _alone(light_intensity=[0.75, 1.0], light_colour=[0.9, 1.0]),
    "ground_tint": _alone(ground_tint=[0.85, 1.0]),
    "ground_colours": _alone(ground_colour_jitter=[-20, 20]),
    "texture_noise": _alone(texture_noise_std=[0, 8]),
    "object_colours": _alone(object_colour=[0.7, 1.3]),
    "camera_jitter": _alone(camera_height=[-0.01, 0.01], camera_tilt_deg=[-3, 3],
                            camera_fov_deg=[-4, 4], camera_forward=[-0.01, 0.01],
                            camera_lateral=[-0.01, 0.01]),
    "image_exposure_blur": _alone(exposure=[0.8, 1.25], blur_sigma=[0.5, 0.8]),
    "image_noise": _alone(noise_std=[1, 5]),
    "distractors_6": _alone(distractors=6),
    "randomize_all_training_ranges": {"randomize": {"enabled": True, "distractors": 6}},
    "lens_radtan": {"camera": {"lens": {"model": "radtan"}}},
    "lens_equidistant": {"camera": {"lens": {"model": "equidistant",
                                             "distortion": [-0.02, 0.003, -0.001, 0.0]}}},
    "actuation_delay_trim_noise": {"actuation": {"delay_steps": 2, "trim": 0.05, "noise_std": 0.02}},
    "movers_2": {"map": "movers"},
}
"""Env kwargs per knob, on top of map=large_loop (movers: a loop with a walking duckie and a driving duckiebot)."""


def _map(name: str):
    from driving.world.map import load_map, parse_map

    if name != "movers":
        return load_map(name)
    tiles = [["curve_left/W", "straight/W", "curve_left/N"], ["straight/S", "grass", "straight/N"],
             ["curve_left/S", "straight/E", "curve_left/E"]]
    objects = {"walker": {"kind": "duckie", "pos": [1.5, 0.3], "rotate": -90, "height": 0.06,
                          "static": False},
               "bot": {"kind": "duckiebot", "pos": [2.7, 1.5], "rotate": 90, "height": 0.12,
                       "static": False}}
    return parse_map({"tile_size": 0.585, "tiles": tiles, "objects": objects}, name="movers")


def _step_ms(kwargs: dict, steps: int) -> float:
    import gymnasium as gym

    import driving.envs  # noqa: F401

    kwargs = dict(kwargs)
    kwargs["map"] = _map(kwargs.get("map", "large_loop"))
    env = gym.make("duckdrive/LaneFollowing-v0", max_episode_steps=10**9, **kwargs)
    rng = np.random.default_rng(0)
    actions = rng.uniform(0.3, 0.5, (steps + 20, 2)).astype(np.float32)
    env.reset(seed=0)
    for a in actions[:20]:  # warm-up (first renders, maps, lookup tables)
        if env.step(a)[2]:
            env.reset()
    t0 = time.perf_counter()
    for a in actions[20:]:
        if env.step(a)[2]:
            env.reset()  # resets count: per-episode draws are part of the cost
    ms = 1e3 * (time.perf_counter() - t0) / steps
    env.close()
    return ms


def _worker(steps: int) -> list[dict]:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    rows = []
    for name, kwargs in KNOBS.items():
        base = _step_ms({}, steps)
        base_load = loadavg()
        ms = _step_ms(kwargs, steps)
        rows.append({"knob": name, "baseline_step_ms": round(base, 3), "baseline_loadavg": base_load,
                     "step_ms": round(ms, 3), "extra_ms": round(ms - base, 3),
                     "relative": round(ms / base, 3) if base > 0 and math.isfinite(base) else None,
                     "loadavg": loadavg()})
    return rows


def run(steps: int = 200) -> dict:
    """All figures, each with /proc/loadavg beside it."""
    ctx = mp.get_context("spawn")
    old = os.environ.get("LP_NUM_THREADS")
    os.environ["LP_NUM_THREADS"] = "1"
    try:
        with ctx.Pool(1) as pool:
            rows = pool.apply(_worker, (steps,))
    finally:
        if old is None:
            os.environ.pop("LP_NUM_THREADS")
        else:
            os.environ["LP_NUM_THREADS"] = old
    return {"suite": "sim2real", "map": "large_loop", "size": "120x160", "backend": "egl",
            "cores": 1, "steps_per_figure": steps, "cpu_count": os.cpu_count(), "results": rows}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--out", default=None, help="a JSON file (default: stdout)")
    args = ap.parse_args(argv)
    text = json.dumps(run(args.steps), indent=2)
    if args.out:
        from driving.files import write_text

        write_text(args.out, text + "\n")
    else:
        sys.stdout.write(text + "\n")


if __name__ == "__main__":
    main()
