"""Collect camera frames for autoencoder pretraining (seed 003, section 3.3.2).

Random actions (or, for a fraction of segments, the scripted lane-following
controller), a teleport to a random drivable pose every `teleport_every` steps,
shards of uint8 frames with map, pose and lane pose per frame. Shard k is drawn
from its own generator (seed, k) and every env is reset at its start, so an
interrupted collection that is run again resumes at the first missing shard and
ends with the same files as one that never stopped.
"""


from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tqdm.contrib.logging import logging_redirect_tqdm

from autoencoder.data import (
    complete_shards,
    remove_partial,
    shard_path,
    write_manifest,
    write_shard,
)
from driving.progress import bar as progress_bar
from driving.training.factory import make_env

log = logging.getLogger("collect")


def _settings(cfg: DictConfig) -> dict[str, Any]:
    """What makes the shards what they are: a resume must use the same."""
    c = cfg.collect
    return {"seed": int(cfg.seed), "total_frames": int(c.total_frames),
            "shard_size": int(c.shard_size), "val_fraction": float(c.val_fraction),
            "teleport_every": int(c.teleport_every), "maps": [str(m) for m in c.maps],
            "controller_fraction": float(c.controller_fraction),
            "controller": OmegaConf.to_container(c.controller, resolve=True),
            "env": OmegaConf.to_container(cfg.env, resolve=True),
            "frame_shape": [int(cfg.obs.height), int(cfg.obs.width), 3],
            # only when on, so collections made before the options keep their manifest
            **({"reset_every_segment": True} if c.get("reset_every_segment") else {}),
            **({"canonical": True} if c.get("canonical") else {})}


def _frame_record(env) -> tuple:
    base = env.unwrapped
    s = base.state
    lp = base.lane_pose()
    lane = (np.nan, np.nan, np.nan) if lp is None else (lp.dist, lp.dot_dir, lp.angle)
    tile = base.map.tile_at(s.x, s.y) or (-1, -1)
    return (s.x, s.y, s.heading), lane, tile


def collect_shard(envs: dict[str, Any], size: int, rng: np.random.Generator,
                  teleport_every: int, controller_fraction: float, controller,
                  reset_every_segment: bool = False, canonical: dict[str, Any] | None = None) -> dict:
    """`size` frames: teleport, then drive teleport_every steps; repeat.

    reset_every_segment: reset the env (seeded from rng) before each teleport, so a
    randomised env (env.kwargs.randomize) draws a new appearance for every segment
    instead of once per shard and per termination.
    canonical: per map, an env in the plain look; each frame's pose is rendered there too,
    into the shard's `canonical` array (the targets of a look-invariant autoencoder).
    """
    for env in envs.values():
        env.reset(seed=int(rng.integers(2**31)))
    names = sorted(envs)
    frames, maps, poses, lanes, tiles, sources, plain = [], [], [], [], [], [], []
    env = None
    name = source = ""
    new_segment = True
    for t in range(size):
        if new_segment or t % teleport_every == 0:
            name = names[int(rng.integers(len(names)))]
            env = envs[name]
            if reset_every_segment and not new_segment:
                env.reset(seed=int(rng.integers(2**31)))
            obs = env.unwrapped.teleport(*env.unwrapped.sample_pose(rng))
            controller.reset()
            source = "controller" if rng.random() < controller_fraction else "random"
            new_segment = False
        pose, lane, tile = _frame_record(env)
        if canonical is not None:
            plain.append(canonical[name].unwrapped.teleport(*pose))
        frames.append(obs)
        maps.append(name)
        poses.append(pose)
        lanes.append(lane)
        tiles.append(tile)
        sources.append(source)
        if source == "controller":
            action = controller.act(env)
        else:
            space = env.action_space
            action = rng.uniform(space.low, space.high).astype(np.float32)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset(seed=int(rng.integers(2**31)))
            new_segment = True
    shard = {"frames": np.stack(frames).astype(np.uint8), "map": np.array(maps),
             "pose": np.array(poses, np.float32), "lane": np.array(lanes, np.float32),
             "tile": np.array(tiles, np.int16), "source": np.array(sources)}
    if canonical is not None:
        shard["canonical"] = np.stack(plain).astype(np.uint8)
    return shard


def collect(cfg: DictConfig) -> dict[str, Any]:
    """Write (or finish) the collection under cfg.collect.out_dir; return a summary."""
    c = cfg.collect
    root = Path(str(c.out_dir)).expanduser().resolve()
    total, size = int(c.total_frames), int(c.shard_size)
    if total < 1 or size < 1 or int(c.teleport_every) < 1:
        raise ValueError("collect.total_frames, shard_size and teleport_every must be >= 1")
    if not c.maps:
        raise ValueError("collect.maps is empty")
    val_fraction = float(c.val_fraction)
    settings = _settings(cfg)
    write_manifest(root, settings)
    for p in remove_partial(root):
        log.warning("removed %s, a shard an interrupted run left half-written", p)
    n_shards = math.ceil(total / size)
    start = complete_shards(root, val_fraction)
    if start:
        log.info("%s: %d of %d shards already complete, resuming", root, min(start, n_shards), n_shards)
    envs: dict[str, Any] = {}
    plain: dict[str, Any] | None = {} if c.get("canonical") else None
    if start < n_shards:
        for name in settings["maps"]:
            env_cfg = OmegaConf.merge(cfg.env, {"kwargs": {"map": name}})
            envs[name] = make_env(env_cfg, None, cfg.obs)
            if plain is not None:  # the same map in the plain look: no randomisation, no movers
                plain_cfg = OmegaConf.merge(env_cfg, {"kwargs": {"randomize": {"enabled": False},
                                                                 "movers": {"enabled": False}}})
                plain[name] = make_env(plain_cfg, None, cfg.obs)
                plain[name].reset(seed=0)
    controller = instantiate(c.controller)
    try:
        with logging_redirect_tqdm(), progress_bar(total=total, initial=min(start * size, total),
                                           unit="frame", desc="collect",
                                           disable=not c.progress) as bar:
            for k in range(start, n_shards):
                n = min(size, total - k * size)
                rng = np.random.default_rng([int(cfg.seed), k])
                shard = collect_shard(envs, n, rng, int(c.teleport_every),
                                      float(c.controller_fraction), controller,
                                      bool(c.get("reset_every_segment", False)), plain)
                path = write_shard(shard_path(root, k, val_fraction), **shard)
                bar.update(n)
                log.debug("wrote %s", path)
    finally:
        for env in [*envs.values(), *(plain or {}).values()]:
            env.close()
    splits = {s: sum(1 for k in range(n_shards) if shard_path(root, k, val_fraction).parent.name == s)
              for s in ("train", "val")}
    log.info("%s: %d frames in %d shards (train %d, val %d shards)", root, total, n_shards,
             splits["train"], splits["val"])
    return {"out_dir": str(root), "frames": total, "shards": n_shards, **{f"{s}_shards": v
                                                                          for s, v in splits.items()}}
