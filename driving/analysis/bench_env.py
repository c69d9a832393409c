"""Env throughput benchmark: steps/s per backend, image size and process count, render share."""

from __future__ import annotations

import multiprocessing as mp
import os
import time

import numpy as np

from driving.analysis.machine import loadavg


def _measure(backend: str, height: int, width: int, steps: int, map_name: str, seed: int) -> dict:
    import gymnasium as gym

    import driving.envs  # noqa: F401

    env = gym.make("duckdrive/LaneFollowing-v0", map=map_name, obs_height=height, obs_width=width,
                   render={"backend": backend}, max_episode_steps=10**9)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    actions = rng.uniform(0.2, 0.6, (steps, 2)).astype(np.float32)
    for a in actions[:20]:  # warm-up
        _, _, term, _, _ = env.step(a)
        if term:
            env.reset()
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    step_time = (time.perf_counter() - t0) / steps
    base = env.unwrapped
    s = base.state
    t0 = time.perf_counter()
    n = max(20, steps // 4)
    for _ in range(n):
        base.scene.render_camera(s.x, s.y, s.heading)
    render_time = (time.perf_counter() - t0) / n
    env.close()
    return {"steps_per_s": 1.0 / step_time, "render_ms": 1e3 * render_time,
            "step_ms": 1e3 * step_time, "render_share": min(1.0, render_time / step_time)}


def _worker(args):
    return _measure(*args)


def run(steps: int = 400, map_name: str = "large_loop") -> dict:
    """All figures, each with /proc/loadavg read before and right after it, and the suite's
    comparisons as ratios measured in this run (the machine is shared: absolute figures from
    two runs do not compare)."""
    results = []
    for backend in ("egl", "tiny"):
        for h, w in ((120, 160), (480, 640)):
            n = steps if h == 120 else max(60, steps // 6)
            before = loadavg()
            r = _measure(backend, h, w, n, map_name, 0)
            results.append({"backend": backend, "size": f"{h}x{w}", "processes": 1,
                            "llvmpipe_threads": "default", **r,
                            "loadavg_before": before, "loadavg": loadavg()})
            # One core per process: Mesa's llvmpipe otherwise spreads one
            # render over every core (LP_NUM_THREADS), so "1 process" above
            # already uses both. Workers are spawned with LP_NUM_THREADS=1.
            for procs in (1, 2):
                before = loadavg()
                ctx = mp.get_context("spawn")
                old = os.environ.get("LP_NUM_THREADS")
                os.environ["LP_NUM_THREADS"] = "1"
                try:
                    with ctx.Pool(procs) as pool:
                        rs = pool.map(_worker, [(backend, h, w, n, map_name, k) for k in range(procs)])
                finally:
                    if old is None:
                        os.environ.pop("LP_NUM_THREADS")
                    else:
                        os.environ["LP_NUM_THREADS"] = old
                results.append({"backend": backend, "size": f"{h}x{w}", "processes": procs,
                                "llvmpipe_threads": 1,
                                "steps_per_s": sum(x["steps_per_s"] for x in rs),
                                "per_process_steps_per_s": [x["steps_per_s"] for x in rs],
                                "render_share": float(np.mean([x["render_share"] for x in rs])),
                                "loadavg_before": before, "loadavg": loadavg()})
    egl1 = next(r for r in results if r["backend"] == "egl" and r["size"] == "120x160"
                and r["processes"] == 1 and r["llvmpipe_threads"] == 1)
    def rate(backend, size, procs, threads):
        return next(r["steps_per_s"] for r in results if r["backend"] == backend
                    and r["size"] == size and r["processes"] == procs
                    and r["llvmpipe_threads"] == threads)

    ratios = {}
    for size in ("120x160", "480x640"):
        ratios[f"tiny_over_egl_{size}"] = rate("tiny", size, 1, "default") / rate("egl", size, 1, "default")
        for backend in ("egl", "tiny"):
            ratios[f"{backend}_2_processes_over_1_{size}"] = rate(backend, size, 2, 1) / rate(backend, size, 1, 1)
    return {"suite": "env", "map": map_name, "cpu_count": os.cpu_count(), "results": results,
            "ratios": {k: round(v, 3) for k, v in ratios.items()},
            "target": {"egl_120x160_one_core_steps_per_s": 250,
                       "measured": egl1["steps_per_s"], "met": egl1["steps_per_s"] >= 250}}
