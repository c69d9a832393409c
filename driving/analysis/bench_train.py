"""Whole-loop training throughput: sequential versus overlapped, measured in one run.

    python scripts/benchmark.py train                      # state and pixel runs
    python scripts/benchmark.py train autoencoder=AE.pt    # and encoded runs (recipe and paper preset)

Each variant trains the recipe (`+recipe=<obs>`) for `steps` env steps from a
fresh run folder: sequential (one env in the learner's process, env step then
update), and overlapped (`train.overlap=true`: the env steps in a spawned worker
while the learner updates; with `num_envs` workers). The figure is env steps and
updates per second of the whole loop (wall clock from the first step to the
last, construction and evaluation excluded), with /proc/loadavg read before and after; the
ratio overlapped / sequential is what the variants are compared by. The sequential row
also splits its wall clock into env stepping, updates and the rest, and `overlap_bound` is
the ratio overlap could at best reach on two cores: the warm-up's env steps have no updates
to overlap with, so wall / (rest + warm-up env + max(env after the warm-up, updates)).
`steady_*` is the same comparison after the warm-up (min(500, steps // 4) steps here, a
recipe's run 1,000 of 15,000): what the rest of a long run gets.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

from driving.analysis.machine import loadavg


def _config(overrides: list[str]):
    from hydra import compose, initialize_config_module

    import driving.training.schema  # noqa: F401

    # conf/ as the package duckdrive_conf: found in a checkout and in an installed wheel.
    with initialize_config_module("duckdrive_conf", version_base="1.3"):
        return compose("train", overrides=overrides)


PAPER = {"paper_encoded": ["+experiment=paper_ddpg_encoded"]}
"""Kinds that train a paper preset instead of a recipe: the paper's DDPG on embeddings (its
300,000-step run is the issue's budget; `paper_encoded/300k_min_*` is that many steps at the
measured whole-loop rate, evaluation excluded)."""


def measure(obs: str, steps: int, overlap: bool, num_envs: int, autoencoder: str | None) -> dict:
    """One training run of `steps` env steps; whole-loop rates."""
    from driving.training.workspace import Workspace

    os.environ.setdefault("WANDB_MODE", "disabled")
    start = min(500, steps // 4)
    base = PAPER[obs] if obs in PAPER else [f"+recipe={obs}"]
    overrides = [*base, "logger=none", "train.progress=false", f"train.total_steps={steps}",
                 f"train.start_steps={start}", f"eval.every={10 * steps}", "eval.episodes=1",
                 "eval.final_episodes=0", f"checkpoint.every={10 * steps}", "replay.capacity=20000",
                 f"train.overlap={str(overlap).lower()}", f"train.num_envs={num_envs}",
                 "env.max_episode_steps=200"]
    if "encoded" in obs:
        overrides.append(f"obs.checkpoint={autoencoder}")
    load_before = loadavg()
    with tempfile.TemporaryDirectory() as run_dir:
        ws = Workspace(_config(overrides), run_dir=run_dir)
        t0 = time.perf_counter()
        ws.train()
        wall = time.perf_counter() - t0
        evals = [json.loads(line) for line in (Path(run_dir) / "eval.jsonl").read_text().splitlines()]
        wall -= sum(e["eval_wall_s"] for e in evals)
        updates = ws.agent.num_updates
        timing = dict(ws.timing)
    env_s, update_s, warm_env = timing["env_s"], timing["update_s"], timing["warmup_env_s"]
    steady_wall = wall - timing["warmup_wall_s"]
    row = {"obs": obs, "overlap": overlap, "num_envs": num_envs, "steps": steps,
           "wall_s": round(wall, 2), "env_steps_per_s": round(steps / wall, 1),
           "updates_per_s": round(updates / wall, 1), "updates": updates,
           "env_s": round(env_s, 2), "update_s": round(update_s, 2),
           "warmup_steps": start, "warmup_wall_s": round(timing["warmup_wall_s"], 2),
           "steady_env_steps_per_s": round((steps - start) / steady_wall, 1),
           "loadavg_before": load_before, "loadavg": loadavg()}
    if not overlap:
        # What overlap could at best give this loop on two cores: after the warm-up the env
        # step and the updates side by side; the warm-up's env steps and the rest (acting, the
        # replay, bookkeeping) still in series.
        rest = max(0.0, wall - env_s - update_s)
        row["other_s"] = round(rest, 2)
        row["warmup_env_s"] = round(warm_env, 2)
        row["overlap_bound"] = round(wall / (rest + warm_env + max(env_s - warm_env, update_s)), 2)
        steady_rest = max(0.0, steady_wall - (env_s - warm_env) - update_s)
        row["steady_overlap_bound"] = round(
            steady_wall / (steady_rest + max(env_s - warm_env, update_s)), 2)
    return row


def run(steps: int = 3000, autoencoder: str | None = None, pixel_steps: int = 600,
        kinds: str = "state,pixels,encoded,paper_encoded") -> dict:
    """Each obs kind (comma-separated `kinds`; encoded needs `autoencoder`) sequential, then
    overlapped with one and with two env workers."""
    kinds = [k for k in kinds.split(",") if "encoded" not in k or autoencoder]
    out: dict = {"loadavg_before": loadavg(), "results": [], "ratios": {}}
    for obs in kinds:
        n = pixel_steps if obs == "pixels" else steps
        seq = measure(obs, n, False, 1, autoencoder)
        out["results"].append(seq)
        for workers in (1, 2):
            over = measure(obs, n, True, workers, autoencoder)
            out["results"].append(over)
            out["ratios"][f"{obs}/overlap_{workers}env_over_sequential"] = round(
                over["env_steps_per_s"] / seq["env_steps_per_s"], 2)
            out["ratios"][f"{obs}/overlap_bound"] = seq["overlap_bound"]
            out["ratios"][f"{obs}/steady_overlap_{workers}env_over_sequential"] = round(
                over["steady_env_steps_per_s"] / seq["steady_env_steps_per_s"], 2)
            out["ratios"][f"{obs}/steady_overlap_bound"] = seq["steady_overlap_bound"]
            if obs in PAPER:
                out["ratios"][f"{obs}/300k_min_overlap_{workers}env"] = round(
                    300_000 / over["env_steps_per_s"] / 60, 1)
        if obs in PAPER:
            out["ratios"][f"{obs}/300k_min_sequential"] = round(
                300_000 / seq["env_steps_per_s"] / 60, 1)
    out["loadavg_after"] = loadavg()
    return out
