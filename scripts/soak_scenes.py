"""Soak the shared pybullet client: make/close cycles across maps, resets across maps in one env,
then env steps with resets.

Not a test: it runs for minutes and prints one JSON record (RSS in MB before, after
warm-up and at the end, per-phase growth, /proc/loadavg beside the figures). The
suite runs a few cycles of it in a subprocess (tests/test_scene.py).

    python scripts/soak_scenes.py --cycles 200 --maps 20 --switches 1000 --steps 200000
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def loadavg() -> str:
    with open("/proc/loadavg") as f:
        return f.read().strip()


def soak_maps(n: int) -> list:
    """n distinct loop maps (4 x 4 to 4 + n//2 wide, with and without cones), built in memory."""
    from driving.world.map import parse_map

    maps = []
    for k in range(n):
        w = 4 + k // 2
        rows = [["grass"] * (w + 2)]
        rows.append(["grass", "curve_left/W"] + ["straight/W"] * (w - 2) + ["curve_left/N", "grass"])
        rows.append(["grass", "straight/S"] + ["grass"] * (w - 2) + ["straight/N", "grass"])
        rows.append(["grass", "curve_left/S"] + ["straight/E"] * (w - 2) + ["curve_left/E", "grass"])
        rows.append(["grass"] * (w + 2))
        objects = {f"cone{c}": {"kind": "cone", "pos": [1.5 + c, 2.5], "height": 0.08}
                   for c in range(k % 2 * (w - 2))}
        maps.append(parse_map({"tile_size": 0.585, "tiles": rows, "objects": objects},
                              f"<soak map {k}>", f"soak{k}"))
    return maps


def soak(cycles: int = 200, n_maps: int = 20, steps: int = 200_000, backend: str = "egl",
         steps_per_cycle: int = 5, warmup: int | None = None, switches: int = 1000) -> dict:
    """Run the soak; returns the JSON-ready record."""
    from driving.envs.lane_following import LaneFollowingEnv

    maps = soak_maps(n_maps)
    render = {"backend": backend}
    warmup = min(cycles, n_maps) if warmup is None else warmup
    record = {"cycles": cycles, "maps": n_maps, "steps": steps, "backend": backend,
              "loadavg_start": loadavg(), "rss_start_mb": round(rss_mb(), 1)}
    t0 = time.perf_counter()
    pose = (1.2, 1.0, math.pi / 2)
    first_frame = None
    frames_identical = True
    curve = []
    for c in range(cycles):
        env = LaneFollowingEnv(map=maps[c % n_maps], render=render)
        env.reset(seed=c)
        for _ in range(steps_per_cycle):
            env.step(env.action_space.sample())
        if c % n_maps == 0:
            frame = env.teleport(*pose)
            first_frame = frame if first_frame is None else first_frame
            frames_identical &= bool(np.array_equal(frame, first_frame))
        env.close()
        if c + 1 == warmup:
            record["rss_after_warmup_mb"] = round(rss_mb(), 1)
        curve.append(round(rss_mb(), 1))
    record["rss_after_cycles_mb"] = round(rss_mb(), 1)
    record["cycles_s"] = round(time.perf_counter() - t0, 1)
    record["cycle_rss_max_mb"] = max(curve) if curve else None
    record["frames_identical_across_cycles"] = frames_identical
    if cycles:
        record["cycle_growth_after_warmup_mb"] = round(
            record["rss_after_cycles_mb"] - record["rss_after_warmup_mb"], 1)

    env = LaneFollowingEnv(map=maps, render=render)  # maps per episode: the scene loads in place
    for k in range(n_maps):  # warm-up: every map shown once
        env.reset(seed=k, options={"map": maps[k]})
    rss_switch0 = rss_mb()
    for k in range(switches):
        env.reset(seed=k)
        env.step(env.action_space.sample())
    env.close()
    record["switches"] = switches
    record["switch_growth_mb"] = round(rss_mb() - rss_switch0, 1)

    t1 = time.perf_counter()
    env = LaneFollowingEnv(map=maps[0], render=render)
    env.reset(seed=0)
    rss_steps0 = rss_mb()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    env.close()
    record["steps_s"] = round(time.perf_counter() - t1, 1)
    record["step_growth_mb"] = round(rss_mb() - rss_steps0, 1)
    record["rss_end_mb"] = round(rss_mb(), 1)
    record["loadavg_end"] = loadavg()
    return record


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=200, help="env make/close cycles")
    ap.add_argument("--maps", type=int, default=20, help="distinct maps the cycles go round")
    ap.add_argument("--switches", type=int, default=1000, help="resets of one env drawing from the maps")
    ap.add_argument("--steps", type=int, default=200_000, help="env steps (with resets) after the cycles")
    ap.add_argument("--backend", default="egl", choices=("egl", "tiny"))
    ap.add_argument("--out", help="also write the JSON record here")
    args = ap.parse_args(argv)
    record = soak(args.cycles, args.maps, args.steps, args.backend, switches=args.switches)
    text = json.dumps(record, indent=2)
    print(text)
    if args.out:
        from driving.files import write_text

        write_text(args.out, text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
