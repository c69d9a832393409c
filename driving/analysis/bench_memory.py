"""Memory across maps: RSS over map switches in one env and over env make/close cycles.

Phases, each on distinct loop maps written to a temp folder as map YAML (sizes and
shapes vary, so each has its own ground):
- `switch`: ONE env, `resets` resets cycling through `switch_maps` maps;
- `cycles`: `cycles` env make/close cycles over `cycle_maps` maps;
- `reset_6x6`: wall time of a reset onto a 6 x 6 map the env has not shown before
  (loading its YAML and the first observation included), at obs 120 x 160;
- `generated`: `generated_resets` resets of an env whose map is the generator spec
  {split: train, size: [6, 6]}: reset wall time (drawing and generating the map included),
  RSS and pybullet bodies after a tenth of them (warm-up) and at the end.
RSS is read after warm-up (one pass through every map of the phase) and at the end;
the target is growth <= 100 MB after warm-up, and a 6 x 6 reset within 100 ms.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from driving.analysis.machine import loadavg

TARGET_GROWTH_MB = 100.0
TARGET_RESET_MS = 100.0
RSS_LIMIT_MB = 6000.0
"""A phase stops (and says so) past this RSS: the machine is shared, and a leak would take it down."""


def rss_mb() -> float:
    """This process's resident set size (MB)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def loop_tiles(grid_w: int, grid_h: int, w: int, h: int, col: int = 0, row: int = 0) -> list[list[str]]:
    """A counter-clockwise rectangular loop w x h tiles (w, h >= 2) at (col, row) in a grass grid."""
    tiles = [["grass"] * grid_w for _ in range(grid_h)]
    r0, r1, c0, c1 = row, row + h - 1, col, col + w - 1
    tiles[r0][c0], tiles[r0][c1] = "curve_left/W", "curve_left/N"
    tiles[r1][c0], tiles[r1][c1] = "curve_left/S", "curve_left/E"
    for c in range(c0 + 1, c1):
        tiles[r0][c], tiles[r1][c] = "straight/W", "straight/E"
    for r in range(r0 + 1, r1):
        tiles[r][c0], tiles[r][c1] = "straight/S", "straight/N"
    return tiles


def write_loop_maps(folder: Path, n: int, prefix: str = "bench") -> list[Path]:
    """n distinct valid loop maps: loops 2..9 x 2..6 tiles inside grids with 1-2 tiles of grass,
    some with duckies and cones on the grass; written as map YAML, returned as paths."""
    shapes = [(w, h, m) for m in (1, 2) for h in range(2, 7) for w in range(2, 10)]
    paths = []
    for k in range(n):
        w, h, margin = shapes[k % len(shapes)]
        variant = k // len(shapes)
        tiles = loop_tiles(w + 2 * margin, h + 2 * margin, w, h, margin, margin)
        objects = {}
        if variant % 2:  # duckies on the grass corners: another scene with the same tiles
            objects = {f"duckie{c}": {"kind": "duckie", "pos": [0.5 + c * (w + 2 * margin - 1), 0.5],
                                      "height": 0.06} for c in range(2)}
        if variant >= 2:
            objects["cone"] = {"kind": "cone", "pos": [0.5, h + 2 * margin - 0.5], "height": 0.08}
        path = folder / f"{prefix}{k:03d}.yaml"
        path.write_text(yaml.safe_dump({"tile_size": 0.585, "tiles": tiles, "objects": objects}))
        paths.append(path)
    return paths


def write_6x6_maps(folder: Path, n: int) -> list[Path]:
    """n distinct 6 x 6 maps: loops of 3..6 x 3..6 tiles at every offset that fits."""
    layouts = [(w, h, c, r) for w in range(3, 7) for h in range(3, 7)
               for c in range(7 - w) for r in range(7 - h)]
    paths = []
    for k in range(n):
        w, h, c, r = layouts[k % len(layouts)]
        path = folder / f"six{k:03d}.yaml"
        path.write_text(yaml.safe_dump({"tile_size": 0.585, "tiles": loop_tiles(6, 6, w, h, c, r)}))
        paths.append(path)
    return paths


def _env(map_path, height: int = 120, width: int = 160):
    from driving.envs.lane_following import LaneFollowingEnv

    return LaneFollowingEnv(map=str(map_path), obs_height=height, obs_width=width,
                            render={"backend": "egl"})


def _switch(env, map_path):
    """The env reset onto another map (Scene.load_map in place)."""
    return env.reset(options={"map": str(map_path)})


def _over_limit(rec: dict, at: int, limit: float) -> bool:
    """True (and the record says where and why) once RSS is past `limit` MB."""
    rss = rss_mb()
    if rss <= limit:
        return False
    rec["stopped"] = {"at": at, "rss_mb": round(rss, 1), "why": f"RSS over rss_limit_mb={limit:g}"}
    return True


def _switch_phase(maps: list[Path], resets: int, steps: int, limit: float) -> dict:
    env = _env(maps[0])
    env.reset(seed=0)
    rec = {"maps": len(maps), "resets": resets, "steps_per_episode": steps,
           "loadavg_start": loadavg(), "rss_start_mb": round(rss_mb(), 1)}
    curve = []
    t0 = time.perf_counter()
    for k in range(resets):
        _switch(env, maps[(k + 1) % len(maps)])
        for _ in range(steps):
            env.step(np.array([0.4, 0.4], np.float32))
        if k + 1 == len(maps):
            rec["rss_after_warmup_mb"] = round(rss_mb(), 1)
        if (k + 1) % 50 == 0:
            curve.append(round(rss_mb(), 1))
        if _over_limit(rec, k + 1, limit):
            break
    env.close()
    return _finish(rec, curve, t0)


def _cycle_phase(maps: list[Path], cycles: int, steps: int, limit: float) -> dict:
    rec = {"maps": len(maps), "cycles": cycles, "steps_per_cycle": steps,
           "loadavg_start": loadavg(), "rss_start_mb": round(rss_mb(), 1)}
    curve = []
    t0 = time.perf_counter()
    for c in range(cycles):
        env = _env(maps[c % len(maps)])
        env.reset(seed=c)
        for _ in range(steps):
            env.step(np.array([0.4, 0.4], np.float32))
        env.close()
        if c + 1 == len(maps):
            rec["rss_after_warmup_mb"] = round(rss_mb(), 1)
        if (c + 1) % 20 == 0:
            curve.append(round(rss_mb(), 1))
        if _over_limit(rec, c + 1, limit):
            break
    return _finish(rec, curve, t0)


def _finish(rec: dict, curve: list[float], t0: float) -> dict:
    rec["seconds"] = round(time.perf_counter() - t0, 1)
    rec["rss_end_mb"] = round(rss_mb(), 1)
    rec["rss_curve_mb"] = curve
    warm = rec.get("rss_after_warmup_mb")  # absent when the phase stopped before its warm-up ended
    rec["growth_after_warmup_mb"] = None if warm is None else round(rec["rss_end_mb"] - warm, 1)
    rec["met"] = warm is not None and "stopped" not in rec \
        and rec["growth_after_warmup_mb"] <= TARGET_GROWTH_MB
    rec["loadavg_end"] = loadavg()
    return rec


def _reset_phase(maps: list[Path]) -> dict:
    env = _env(maps[0])
    env.reset(seed=0)
    times = []
    before = loadavg()
    for m in maps[1:]:
        t0 = time.perf_counter()
        obs, _ = _switch(env, m)
        times.append(1e3 * (time.perf_counter() - t0))
        assert obs.shape == (120, 160, 3)
    env.close()
    median = float(np.median(times))
    return {"maps": len(maps) - 1, "obs": "120x160", "median_ms": round(median, 1),
            "p90_ms": round(float(np.percentile(times, 90)), 1), "max_ms": round(max(times), 1),
            "met": median <= TARGET_RESET_MS, "loadavg_before": before, "loadavg": loadavg()}


def _generated_phase(resets: int, warmup: int, limit: float) -> dict:
    """Resets of one env whose map is a generator spec: wall time and RSS after warm-up."""
    from driving.envs.lane_following import LaneFollowingEnv
    from driving.sim.client import SharedClient

    env = LaneFollowingEnv(map={"split": "train", "size": [6, 6]}, render={"backend": "egl"})
    env.reset(seed=0)
    rec = {"resets": resets, "warmup": warmup, "spec": "{split: train, size: [6, 6]}",
           "obs": "120x160", "loadavg_start": loadavg(), "rss_start_mb": round(rss_mb(), 1)}
    times, curve = [], []
    t0 = time.perf_counter()
    for k in range(resets):
        t = time.perf_counter()
        env.reset()
        times.append(1e3 * (time.perf_counter() - t))
        if k + 1 == warmup:
            rec["rss_after_warmup_mb"] = round(rss_mb(), 1)
            rec["bodies_after_warmup"] = SharedClient.client.getNumBodies()
        if (k + 1) % 200 == 0:
            curve.append(round(rss_mb(), 1))
        if _over_limit(rec, k + 1, limit):
            break
    rec["bodies_end"] = SharedClient.client.getNumBodies()
    env.close()
    median = float(np.median(times))
    rec.update(median_ms=round(median, 1), p90_ms=round(float(np.percentile(times, 90)), 1),
               max_ms=round(max(times), 1), reset_met=median <= TARGET_RESET_MS)
    return _finish(rec, curve, t0)


def run(resets: int = 1000, switch_maps: int = 100, cycles: int = 200, cycle_maps: int = 60,
        steps: int = 5, six_maps: int = 21, phases: str = "switch,cycles,reset,generated",
        rss_limit_mb: int = int(RSS_LIMIT_MB), generated_resets: int = 2000) -> dict:
    """All phases in this one process, in order (each phase's warm-up is its own first pass)."""
    wanted = phases.split(",")
    with open("/proc/cpuinfo") as f:
        cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), "n/a")
    out = {"suite": "memory", "cpu": cpu, "cpu_count": os.cpu_count(), "backend": "egl",
           "target": {"growth_after_warmup_mb": TARGET_GROWTH_MB, "reset_6x6_ms": TARGET_RESET_MS}}
    with tempfile.TemporaryDirectory(prefix="duckdrive_bench_maps_") as tmp:
        folder = Path(tmp)
        if "switch" in wanted:
            out["switch"] = _switch_phase(write_loop_maps(folder, switch_maps, "switch"), resets, steps,
                                          rss_limit_mb)
        if "cycles" in wanted:
            out["cycles"] = _cycle_phase(write_loop_maps(folder, cycle_maps, "cycle"), cycles, steps,
                                         rss_limit_mb)
        if "reset" in wanted:
            out["reset_6x6"] = _reset_phase(write_6x6_maps(folder, six_maps))
        if "generated" in wanted:
            out["generated_6x6"] = _generated_phase(generated_resets, generated_resets // 10,
                                                    rss_limit_mb)
    return out
