"""How fast TD3 updates: `python scripts/benchmark.py agent` (the lead's dispatcher) calls `run`.

Gradient updates per second on random batches (no env, no replay sampling), for
- pixels at 120 x 160: batch 64 and 256; separate (the paper's) and shared
  encoders; fp32 and bf16 autocast; channels_last off and on;
- 480-dim vectors (the paper's encoded state): batch 64 and 256, fp32 and bf16;
plus replay bytes per transition and the replay's frame-stack sampling (stacks stored whole
or rebuilt from one frame per slot). /proc/loadavg is logged beside every figure,
since the machine is shared and a loaded core halves a rate.
Targets, as ratios: shared + bf16 + channels_last >= 3x the paper-faithful fp32
rate, and vector TD3 >= 150 updates/s at batch 256.

And ours against Stable-Baselines3's TD3 in the same process (`parts=sb3` alone):
the recipes' agents (pixels_drq at 120 x 160; state on the lane world's STATE_FIELDS with
400-300) against CnnPolicy and MlpPolicy [400, 300] on the same observations, batch and
torch threads, their timed blocks interleaved; with both learners' network sizes and where
our update spends its time. Targets (issue 38): >= 3x on pixels, >= 2x on vectors at batch 256.
"""

from __future__ import annotations

import copy
import importlib.util
import json
import logging
import math
import os
import platform
import statistics
import time
from typing import Any

import numpy as np
import torch

from driving.agents.device import native_bf16
from driving.agents.networks import VECTOR_HIDDEN
from driving.agents.td3 import TD3Agent
from driving.analysis.machine import loadavg
from driving.files import write_text
from driving.training.replay import Batch, ReplayBuffer

log = logging.getLogger(__name__)

PIXEL_SHAPE = (120, 160, 3)
VECTOR_DIM = 480


def _batch(obs_shape: tuple[int, ...], size: int, seed: int = 0) -> Batch:
    rng = np.random.default_rng(seed)
    if len(obs_shape) == 3:
        obs = rng.integers(0, 256, (size, *obs_shape), dtype=np.uint8)
        next_obs = rng.integers(0, 256, (size, *obs_shape), dtype=np.uint8)
    else:
        obs = rng.standard_normal((size, *obs_shape), dtype=np.float32)
        next_obs = rng.standard_normal((size, *obs_shape), dtype=np.float32)
    return Batch(obs, rng.uniform(-1, 1, (size, 2)).astype(np.float32),
                 rng.standard_normal(size).astype(np.float32), next_obs,
                 (rng.random(size) < 0.01).astype(np.float32))


def measure(obs_shape: tuple[int, ...], obs_kind: str, batch_size: int, warmup: int,
            min_updates: int, min_seconds: float, windows: int = 1, device: str = "cpu",
            **agent_kwargs: Any) -> dict[str, Any]:
    """Updates/s of one TD3 configuration: the median (and best) of `windows` timed
    windows, each of at least `min_updates` updates and `min_seconds`. Updates go in
    pairs, so each window holds as many actor updates as policy_delay 2 makes."""
    torch.manual_seed(0)
    agent = TD3Agent(obs_shape, obs_kind, [0.0, -1.0], [1.0, 1.0], device=device,
                     batch_size=batch_size, **agent_kwargs)
    batch = _batch(obs_shape, batch_size)
    for _ in range(warmup):
        agent.update(batch)
    load_before = loadavg()
    rates, total = [], 0
    for _ in range(windows):
        updates, start = 0, time.perf_counter()
        while updates < min_updates or time.perf_counter() - start < min_seconds:
            agent.update(batch)
            agent.update(batch)
            updates += 2
        rates.append(updates / (time.perf_counter() - start))
        total += updates
    return {
        "obs": obs_kind, "batch_size": batch_size, **agent_kwargs,
        "updates": total, "updates_per_s": round(statistics.median(rates), 3),
        "updates_per_s_best": round(max(rates), 3),
        "loadavg_before": load_before, "loadavg_after": loadavg(),
    }


def flushes_denormals() -> bool:
    """Whether this thread flushes denormals to zero now (torch has no getter)."""
    return bool((torch.tensor([1e-39], dtype=torch.float32) * 1.0).item() == 0.0)


def measure_denormal_adam(steps: int = 200, fraction: float = 0.4) -> dict[str, Any]:
    """The fused Adam step of the encoded critic's parameters (2 x (482x400, 400x300, 300x1))
    with a `fraction` of the moments denormal and their gradients zero, as a run on ReLU
    embeddings leaves them (inputs that are exactly zero give zero gradients, and the moments
    decay below float32's smallest normal), with torch.set_flush_denormal off and on."""
    shapes = [(2, 482, 400), (2, 1, 400), (2, 400, 300), (2, 1, 300), (2, 300, 1), (2, 1, 1)]
    rates = {}
    was_flushing = flushes_denormals()
    for flush in (False, True):
        torch.set_flush_denormal(flush)
        gen = torch.Generator().manual_seed(0)
        params = [torch.nn.Parameter(torch.randn(s, generator=gen) * 0.05) for s in shapes]
        opt = torch.optim.Adam(params, lr=1e-3, fused=True)
        for p in params:
            p.grad = torch.randn(p.shape, generator=gen) * 1e-3
        opt.step()
        for p in params:
            dead = torch.rand(p.shape, generator=gen) < fraction
            p.grad[dead] = 0.0
            state = opt.state[p]
            state["exp_avg"][dead] = 1e-39
            state["exp_avg_sq"][dead] = 1e-39
        load_before = loadavg()
        start = time.perf_counter()
        for _ in range(steps):
            opt.step()
        rates["flush" if flush else "plain"] = {
            "ms_per_step": round((time.perf_counter() - start) / steps * 1e3, 4),
            "loadavg_before": load_before, "loadavg_after": loadavg()}
    torch.set_flush_denormal(was_flushing)
    rates["plain_over_flush"] = round(rates["plain"]["ms_per_step"]
                                      / rates["flush"]["ms_per_step"], 3)
    return rates


def measure_random_shift(batch_size: int = 64, pad: int = 4, repeats: int = 30) -> dict[str, Any]:
    """DrQ's random shift of a batch of uint8 camera frames, both ways in one run: the
    advanced-indexing gather (the GPU's way) and the CPU's pad-and-crop; same pixels."""
    from driving.agents.ddpg import random_shift

    frames = torch.randint(0, 256, (batch_size, *PIXEL_SHAPE), dtype=torch.uint8,
                           generator=torch.Generator().manual_seed(0))
    rates: dict[str, Any] = {"batch_size": batch_size, "pad": pad}
    for name, gather in (("gather", True), ("crop", False), ("gather_again", True)):
        gen = torch.Generator().manual_seed(1)
        random_shift(frames, pad, gen, gather=gather)
        load_before = loadavg()
        start = time.perf_counter()
        for _ in range(repeats):
            random_shift(frames, pad, gen, gather=gather)
        rates[name] = {"ms": round((time.perf_counter() - start) / repeats * 1e3, 3),
                       "loadavg_before": load_before, "loadavg_after": loadavg()}
    gather_ms = min(rates["gather"]["ms"], rates["gather_again"]["ms"])
    rates["gather_over_crop"] = round(gather_ms / rates["crop"]["ms"], 3)
    return rates


def measure_stack_sampling(frame_stack: int = 3, batch_size: int = 64, capacity: int = 2000,
                           n_step: int = 3, repeats: int = 20) -> dict[str, Any]:
    """Sampling a batch of frame stacks from the replay, both ways in one run: stored whole
    (k frames per slot) and stored once and rebuilt (one frame per slot, replay.py); the
    same episodes of random frames, 3-step returns as the pixel recipe; ms and memory."""
    rng = np.random.default_rng(0)
    shape = (*PIXEL_SHAPE[:2], PIXEL_SHAPE[2] * frame_stack)
    frames = rng.integers(0, 256, (64, *shape), dtype=np.uint8)
    rows: dict[str, Any] = {"frame_stack": frame_stack, "batch_size": batch_size,
                            "capacity": capacity}
    for name, stack in (("whole", 1), ("rebuilt", frame_stack), ("whole_again", 1)):
        buffer = ReplayBuffer(shape, np.uint8, 2, capacity, n_step=n_step, frame_stack=stack)
        buffer.start_episode(frames[0])
        for t in range(capacity):
            end = t % 500 == 499
            buffer.add(np.zeros(2, np.float32), 0.0, frames[t % 64], False, end)
            if end:
                buffer.start_episode(frames[(t + 1) % 64])
        buffer.sample(batch_size)
        load_before = loadavg()
        start = time.perf_counter()
        for _ in range(repeats):
            buffer.sample(batch_size)
        rows[name] = {"ms": round((time.perf_counter() - start) / repeats * 1e3, 3),
                      "frame_bytes": int(buffer.obs.nbytes),
                      "loadavg_before": load_before, "loadavg_after": loadavg()}
    whole_ms = min(rows["whole"]["ms"], rows["whole_again"]["ms"])
    rows["rebuilt_over_whole_ms"] = round(rows["rebuilt"]["ms"] / whole_ms, 3)
    rows["whole_over_rebuilt_memory"] = round(
        rows["whole"]["frame_bytes"] / rows["rebuilt"]["frame_bytes"], 3)
    return rows


# -- against Stable-Baselines3's TD3, in one process ------------------------------------------

RECIPES = {"pixels": "pixels_drq", "vector": "state"}
"""The recipe whose agent each comparison builds (conf/recipe/)."""


def _recipe_algo(recipe: str, batch_size: int, device: str) -> dict[str, Any]:
    """The `algo` node of a recipe as training composes it, at `batch_size`."""
    from hydra import compose, initialize_config_module

    import driving.training.schema  # noqa: F401  (the ConfigStore the recipes extend)
    from driving.training.factory import plain

    with initialize_config_module("duckdrive_conf", version_base="1.3"):
        cfg = compose("train", overrides=[f"+recipe={recipe}", f"device={device}",
                                          f"algo.batch_size={batch_size}"])
    return plain(cfg.algo)


def _still_env(obs_space: Any, action_space: Any) -> Any:
    """A gymnasium env that only carries the spaces SB3 builds its networks from."""
    import gymnasium as gym

    class StillEnv(gym.Env):
        def __init__(self):
            self.observation_space, self.action_space = obs_space, action_space

        def reset(self, *, seed: int | None = None, options: dict | None = None):
            super().reset(seed=seed)
            return np.zeros(obs_space.shape, obs_space.dtype), {}

        def step(self, action):
            return np.zeros(obs_space.shape, obs_space.dtype), 0.0, False, False, {}

    return StillEnv()


def _sb3_td3(kind: str, obs_space: Any, action_space: Any, batch_size: int, buffer_size: int,
             device: str, seed: int = 0) -> Any:
    """SB3's TD3 (CnnPolicy for pixels, MlpPolicy 400-300 for vectors) with its replay buffer
    full of random transitions, ready for `train(gradient_steps, batch_size)`."""
    from stable_baselines3 import TD3
    from stable_baselines3.common.logger import Logger

    policy, policy_kwargs = (("CnnPolicy", {}) if kind == "pixels"
                             else ("MlpPolicy", {"net_arch": list(VECTOR_HIDDEN)}))
    model = TD3(policy, _still_env(obs_space, action_space), buffer_size=buffer_size,
                learning_starts=0, batch_size=batch_size, policy_kwargs=policy_kwargs,
                seed=seed, device=device, verbose=0)
    model.set_logger(Logger(folder=None, output_formats=[]))
    replay, rng = model.replay_buffer, np.random.default_rng(seed)
    for name in ("observations", "next_observations"):  # channels first already, for images
        frames = getattr(replay, name)
        frames[:] = (rng.integers(0, 256, frames.shape, dtype=np.uint8) if frames.dtype == np.uint8
                     else rng.standard_normal(frames.shape, dtype=np.float32))
    replay.actions[:] = rng.uniform(-1, 1, replay.actions.shape)
    replay.rewards[:] = rng.standard_normal(replay.rewards.shape)
    replay.dones[:] = rng.random(replay.dones.shape) < 0.01
    replay.full, replay.pos = True, 0
    return model


def _parameters(module: torch.nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def _macs_per_image(encoder: torch.nn.Module, example: torch.Tensor) -> int:
    """Multiply-accumulates of one image through an encoder's convolutions and linear layers,
    counted by hooks on a forward pass of a copy (the encoder's own BatchNorm stays as it is)."""
    counted = copy.deepcopy(encoder).eval()
    macs = [0]

    def count(layer: torch.nn.Module, _inputs: Any, output: torch.Tensor) -> None:
        if isinstance(layer, torch.nn.Conv2d):
            per_output = layer.in_channels // layer.groups * math.prod(layer.kernel_size)
            macs[0] += output[0].numel() * per_output
        else:
            macs[0] += layer.in_features * layer.out_features

    for layer in counted.modules():
        if isinstance(layer, torch.nn.Conv2d | torch.nn.Linear):
            layer.register_forward_hook(count)
    with torch.no_grad():
        counted(example)
    return macs[0]


def _networks(agent: TD3Agent, model: Any, kind: str, obs_shape: tuple[int, ...]) -> dict:
    """Both learners' networks: parameters (online; each target is a copy) and, for pixels, the
    CNN and its cost per image."""
    ours: dict[str, Any] = {
        "encoder_parameters": _parameters(agent.encoder),
        "actor_parameters": _parameters(agent.actor),
        "critic_parameters": _parameters(agent.critic), "num_q": agent.num_q,
        "policy_delay": agent.policy_delay, "fused_adam": True}
    sb3: dict[str, Any] = {
        "actor_parameters": _parameters(model.actor),
        "critic_parameters": _parameters(model.critic), "num_q": model.critic.n_critics,
        "policy_delay": model.policy_delay, "net_arch": model.policy.net_arch,
        "share_features_extractor": model.policy.share_features_extractor}
    if kind == "pixels":
        ours.update(cnn=f"{type(agent.encoder).__name__} (the paper's Table 1): 4 x 32-channel "
                        "convolutions 8/2, 4/2, 4/2, 4/1 with BatchNorm; one encoder, trained by "
                        "the critic, read detached by the actor",
                    features=agent.encoder.out_dim,
                    cnn_macs_per_image=_macs_per_image(
                        agent.encoder, torch.zeros((1, *obs_shape), dtype=torch.uint8)))
        extractor = model.actor.features_extractor
        sb3.update(cnn=f"{type(extractor).__name__} (DQN's): convolutions 32 8/4, 64 4/2, 64 3/1, "
                       f"then linear to {extractor.features_dim}; no BatchNorm; actor and critic "
                       "each own one (and their targets)",
                   features=extractor.features_dim,
                   cnn_macs_per_image=_macs_per_image(
                       extractor, torch.zeros((1, *model.observation_space.shape))))
    else:
        ours["hidden"] = [layer.out_features for layer in agent.actor.head
                          if isinstance(layer, torch.nn.Linear)][:-1]
    return {"ours": ours, "sb3": sb3}


def _rate_block(step: Any, updates: int) -> dict[str, Any]:
    """`step(updates)` once, timed on the wall clock and in this process's CPU time."""
    load_before = loadavg()
    wall, cpu = time.perf_counter(), time.process_time()
    step(updates)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return {"updates_per_s": round(updates / wall, 3),
            "updates_per_cpu_s": round(updates / cpu, 3) if cpu > 0 else None,
            "loadavg_before": load_before, "loadavg_after": loadavg()}


def update_phases(agent: TD3Agent, batch: Batch, updates: int) -> dict[str, Any]:
    """Where one update of ours spends its time: ms per update in each call `update` makes,
    from timers wrapped around those calls (the agent's code unchanged). The phases do not
    nest; what is left is the two backward passes, zero_grad, the losses and the copies in."""
    from driving.agents import ddpg

    spent: dict[str, float] = dict.fromkeys(
        ("random_shift", "target_q", "encoder_forward", "critic_forward", "actor_forward",
         "critic_adam", "actor_adam", "soft_update"), 0.0)

    def timed(name: str, fn: Any) -> Any:
        def call(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[name] += time.perf_counter() - start
        return call

    wrapped = [(agent, "target_q", "target_q"), (agent.encoder, "forward", "encoder_forward"),
               (agent.critic, "forward", "critic_forward"), (agent.actor, "preact", "actor_forward"),
               (agent.critic_opt, "step", "critic_adam"), (agent.actor_opt, "step", "actor_adam"),
               (agent, "_soft_update", "soft_update")]
    shift = ddpg.random_shift
    for owner, attr, name in wrapped:
        setattr(owner, attr, timed(name, getattr(owner, attr)))
    ddpg.random_shift = timed("random_shift", shift)
    try:
        load_before, start = loadavg(), time.perf_counter()
        for _ in range(updates):
            agent.update(batch)
        total = time.perf_counter() - start
    finally:
        ddpg.random_shift = shift
        for owner, attr, _ in wrapped:
            delattr(owner, attr)  # the class's method again
    ms = {name: round(seconds / updates * 1e3, 3) for name, seconds in spent.items()}
    ms["backward_and_rest"] = round((total - sum(spent.values())) / updates * 1e3, 3)
    return {"updates": updates, "ms_per_update": round(total / updates * 1e3, 3),
            "phases_ms_per_update": ms,
            "phases_share": {k: round(v / (total / updates * 1e3), 3) for k, v in ms.items()},
            "loadavg_before": load_before, "loadavg_after": loadavg()}


def top_ops(step: Any, updates: int, count: int = 10) -> dict[str, Any]:
    """torch.profiler's costliest operators over `step(updates)`, by self CPU time, and the
    floating-point work it counts per update: matmuls forward and backward and forward
    convolutions (it does not count convolution backward)."""
    from torch.profiler import ProfilerActivity, profile

    with profile(activities=[ProfilerActivity.CPU], with_flops=True) as prof:
        step(updates)
    events = sorted(prof.key_averages(), key=lambda e: e.self_cpu_time_total, reverse=True)
    total = sum(e.self_cpu_time_total for e in events) or 1.0
    return {
        "counted_gflop_per_update": round(sum(e.flops for e in events) / updates / 1e9, 4),
        "ops": [{"op": e.key, "self_ms_per_update": round(e.self_cpu_time_total / updates / 1e3, 3),
                 "share": round(e.self_cpu_time_total / total, 3), "calls": e.count,
                 "gflop_per_update": round(e.flops / updates / 1e9, 4)}
                for e in events[:count]]}


def compare_sb3(kind: str, batch_size: int, updates: int = 2, windows: int = 5, warmup: int = 2,
                image_shape: tuple[int, ...] = PIXEL_SHAPE, threads: int = 1,
                device: str = "cpu", profile_updates: int = 2) -> dict[str, Any]:
    """Ours (the recipe's agent) against SB3's TD3 on the same observations, batch and threads,
    in this process: `windows` pairs of timed blocks of `updates` critic updates each (a
    multiple of policy_delay 2, so each block holds its share of actor updates), the two
    learners' blocks interleaved and their order alternated so that the load hits both alike.
    SB3's blocks are `model.train(gradient_steps=updates)`, which samples its replay buffer in
    each step (its sampling is timed apart too); ours update on one random batch."""
    import gymnasium as gym

    from driving.envs.lane_following import STATE_FIELDS
    from driving.training.factory import make_agent

    if updates % 2:
        raise ValueError(f"updates={updates}: a block must hold whole policy_delay cycles (even)")
    torch.set_num_threads(threads)
    obs_shape = tuple(image_shape) if kind == "pixels" else (len(STATE_FIELDS),)
    obs_space = (gym.spaces.Box(0, 255, obs_shape, np.uint8) if kind == "pixels"
                 else gym.spaces.Box(-np.inf, np.inf, obs_shape, np.float32))
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    algo = _recipe_algo(RECIPES[kind], batch_size, device)
    torch.manual_seed(0)
    agent = make_agent(algo, obs_space, action_space)
    batch = _batch(obs_shape, batch_size)
    model = _sb3_td3(kind, obs_space, action_space, batch_size, max(1000, 4 * batch_size), device)
    torch.set_num_threads(threads)  # whatever SB3 set while it built itself

    def ours(n: int) -> None:
        for _ in range(n):
            agent.update(batch)

    def sb3(n: int) -> None:
        model.train(gradient_steps=n, batch_size=batch_size)

    ours(warmup)
    sb3(warmup)
    rows: dict[str, list[dict[str, Any]]] = {"ours": [], "sb3": []}
    for window in range(windows):
        order = (("ours", ours), ("sb3", sb3)) if window % 2 == 0 else (("sb3", sb3), ("ours", ours))
        for name, step in order:
            rows[name].append(_rate_block(step, updates))
    sample_load, start = loadavg(), time.perf_counter()
    for _ in range(updates):
        model.replay_buffer.sample(batch_size)
    sample_ms = (time.perf_counter() - start) / updates * 1e3

    def median(name: str, key: str) -> float:
        return statistics.median(row[key] for row in rows[name])

    ratio = median("ours", "updates_per_s") / median("sb3", "updates_per_s")
    per_window = [o["updates_per_s"] / s["updates_per_s"]
                  for o, s in zip(rows["ours"], rows["sb3"], strict=True)]
    return {
        "obs": kind, "obs_shape": list(obs_shape), "batch_size": batch_size,
        "torch_threads": torch.get_num_threads(), "device": device,
        "recipe": RECIPES[kind],
        "ours_config": {k: algo[k] for k in ("shared_encoder", "channels_last", "augment_shift",
                                             "dropout", "vector_hidden", "policy_noise",
                                             "noise_clip", "policy_delay")}
                       | {"bf16": agent.bf16},
        "networks": _networks(agent, model, kind, obs_shape),
        "updates_per_block": updates, "windows": windows,
        "ours_updates_per_s": round(median("ours", "updates_per_s"), 3),
        "sb3_updates_per_s": round(median("sb3", "updates_per_s"), 3),
        "ours_over_sb3": round(ratio, 3),
        "ours_over_sb3_per_window": [round(r, 3) for r in per_window],
        "ours_over_sb3_cpu_time": round(median("ours", "updates_per_cpu_s")
                                        / median("sb3", "updates_per_cpu_s"), 3),
        "sb3_replay_sample_ms": round(sample_ms, 3), "sb3_replay_sample_loadavg": sample_load,
        "blocks": rows,
        "ours_phases": update_phases(agent, batch, profile_updates),
        "ours_profile": top_ops(ours, profile_updates),
        "sb3_profile": top_ops(sb3, profile_updates),
    }


RESOLUTIONS = ((120, 160), (60, 80), (64, 64))
"""Frame sizes the resolution part measures: the paper's, half of it, and a square one as
small as the paper's CNN takes with room to spare (it needs 50 x 50)."""


def resolution(device: str = "cpu", threads: int = 1, batches: tuple[int, ...] = (64, 128),
               updates: int = 4, windows: int = 5, warmup: int = 2) -> dict[str, Any]:
    """Issue 38's input-size lever: the pixel recipe's agent (pixels_drq: shared encoder,
    DrQ shifts, its bf16 and channels_last settings) at each of RESOLUTIONS and `batches`, its
    timed blocks interleaved across the sizes (order rotated each window) so the load hits
    every size alike; the ratio of each size's median updates/s to 120 x 160's at that batch."""
    import gymnasium as gym

    from driving.training.factory import make_agent

    torch.set_num_threads(threads)
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    rows: list[dict[str, Any]] = []
    for batch_size in batches:
        algo = _recipe_algo(RECIPES["pixels"], batch_size, device)
        steps, blocks = {}, {}
        for h, w in RESOLUTIONS:
            shape = (h, w, 3)
            torch.manual_seed(0)
            agent = make_agent(algo, gym.spaces.Box(0, 255, shape, np.uint8), action_space)
            batch = _batch(shape, batch_size)

            def step(n: int, agent: Any = agent, batch: Batch = batch) -> None:
                for _ in range(n):
                    agent.update(batch)

            step(warmup)
            steps[(h, w)], blocks[(h, w)] = step, []
        sizes = list(RESOLUTIONS)
        for window in range(windows):
            for size in sizes[window % len(sizes):] + sizes[:window % len(sizes)]:
                blocks[size].append(_rate_block(steps[size], updates))
        base = statistics.median(b["updates_per_s"] for b in blocks[RESOLUTIONS[0]])
        for (h, w), timed in blocks.items():
            rate = statistics.median(b["updates_per_s"] for b in timed)
            rows.append({"height": h, "width": w, "batch_size": batch_size,
                         "updates_per_s": round(rate, 3), "over_120x160": round(rate / base, 3),
                         "updates_per_cpu_s": statistics.median(b["updates_per_cpu_s"] or 0.0
                                                                for b in timed),
                         "blocks": timed})
            print(json.dumps({k: v for k, v in rows[-1].items() if k != "blocks"}), flush=True)
    return {"recipe": RECIPES["pixels"], "torch_threads": threads, "device": device,
            "updates_per_block": updates, "windows": windows, "rows": rows}


TARGETS = {"pixels": 3.0, "vector": 2.0}
"""Issue 38's targets: ours over SB3's TD3 in updates/s, pixels (CnnPolicy) and vectors at
batch 256 (MlpPolicy)."""


def vs_sb3(device: str = "cpu", threads: int = 1, pixel_batch: int = 64, vector_batch: int = 256,
           windows: int = 5, required: bool = False) -> dict[str, Any]:
    """Both comparisons, their targets and whether each is met. Without stable_baselines3:
    an error when `required`, else a logged skip that the JSON records."""
    if importlib.util.find_spec("stable_baselines3") is None:
        if required:
            raise ModuleNotFoundError("parts=sb3 needs stable_baselines3 (pip install -e .[dev])")
        log.warning("stable_baselines3 is not installed: the comparison with SB3 is skipped")
        return {"skipped": "stable_baselines3 is not installed (pip install -e .[dev])"}
    import stable_baselines3

    rows = {"pixels": compare_sb3("pixels", pixel_batch, updates=2, windows=windows,
                                  threads=threads, device=device),
            "vector": compare_sb3("vector", vector_batch, updates=200, windows=windows,
                                  threads=threads, device=device, profile_updates=50)}
    for kind, row in rows.items():
        print(json.dumps({f"vs_sb3_{kind}": {k: row[k] for k in (
            "batch_size", "ours_updates_per_s", "sb3_updates_per_s", "ours_over_sb3")}}),
            flush=True)
    return {
        "stable_baselines3": stable_baselines3.__version__,
        **rows,
        "targets": {f"{kind}_ours_over_sb3_at_least": target for kind, target in TARGETS.items()},
        "met": {kind: rows[kind]["ours_over_sb3"] >= target for kind, target in TARGETS.items()},
    }


def _ours(device: str, pixel_batches: tuple[int, ...],
          vector_batches: tuple[int, ...]) -> dict[str, Any]:
    """Our TD3's own figures: updates/s per configuration, their ratios, the denormal, shift
    and stack-sampling costs, replay bytes."""
    pixels = []
    for batch_size in pixel_batches:
        for shared in (False, True):
            for bf16 in (False, True):
                for channels_last in (False, True):
                    pixels.append(measure(
                        PIXEL_SHAPE, "pixels", batch_size, warmup=1, min_updates=2,
                        min_seconds=1.0, device=device, shared_encoder=shared, bf16=bf16,
                        channels_last=channels_last, dropout=0.5))
                    print(json.dumps(pixels[-1]), flush=True)
    vectors = []
    for batch_size in vector_batches:
        for bf16 in (False, True):
            vectors.append(measure((VECTOR_DIM,), "vector", batch_size, warmup=10,
                                   min_updates=10, min_seconds=0.5, windows=5, device=device,
                                   bf16=bf16))
            print(json.dumps(vectors[-1]), flush=True)

    denormal_adam = measure_denormal_adam()
    print(json.dumps({"denormal_adam": denormal_adam}), flush=True)
    shift = measure_random_shift()
    print(json.dumps({"random_shift": shift}), flush=True)
    stacks = measure_stack_sampling()
    print(json.dumps({"frame_stack_sampling": stacks}), flush=True)

    def rate(rows: list[dict], **match: Any) -> float:
        return next(r["updates_per_s"] for r in rows
                    if all(r.get(k) == v for k, v in match.items()))

    ratios = {
        f"pixels_batch{b}_shared_bf16_cl_over_separate_fp32":
            round(rate(pixels, batch_size=b, shared_encoder=True, bf16=True, channels_last=True)
                  / rate(pixels, batch_size=b, shared_encoder=False, bf16=False,
                         channels_last=False), 3)
        for b in pixel_batches
    }
    # bf16's own effect, what algo.bf16=auto decides on (below 1 where bf16 is emulated).
    ratios.update({
        f"pixels_batch{b}_shared_bf16_cl_over_shared_fp32_cl":
            round(rate(pixels, batch_size=b, shared_encoder=True, bf16=True, channels_last=True)
                  / rate(pixels, batch_size=b, shared_encoder=True, bf16=False,
                         channels_last=True), 3)
        for b in pixel_batches
    })
    return {
        "torch_threads": torch.get_num_threads(),
        "pixels": pixels,
        "vector": vectors,
        "ratios": ratios,
        "denormal_adam": denormal_adam,
        "random_shift": shift,
        "frame_stack_sampling": stacks,
        "targets": {
            "shared_bf16_cl_over_separate_fp32_at_least": 3.0,
            "vector_batch256_updates_per_s_at_least": 150.0,
            "vector_batch256_best_updates_per_s":
                max((r["updates_per_s"] for r in vectors if r["batch_size"] == 256), default=None),
        },
        "replay_bytes_per_transition": {
            "pixels_120x160": ReplayBuffer.bytes_per_slot(PIXEL_SHAPE, np.uint8, 2),
            f"vector_{VECTOR_DIM}": ReplayBuffer.bytes_per_slot((VECTOR_DIM,), np.float32, 2),
            "pixels_120x160_capacity_100000_GB":
                ReplayBuffer.bytes_needed(PIXEL_SHAPE, np.uint8, 2, 100_000) / 1e9,
            "pixels_120x160_stack3_capacity_100000_GB":
                ReplayBuffer.bytes_needed((*PIXEL_SHAPE[:2], 9), np.uint8, 2, 100_000, 3) / 1e9,
        },
    }


def _batches(value: int | tuple[int, ...] | list[int]) -> tuple[int, ...]:
    """Batch sizes as given on the command line: one int, or a tuple or list of them."""
    return tuple(value) if isinstance(value, tuple | list) else (int(value),)


def run(out_path: str | os.PathLike | None = None, device: str = "cpu",
        num_threads: int | None = None, pixel_batches: tuple[int, ...] = (64, 256),
        vector_batches: tuple[int, ...] = (64, 256), parts: str = "ours,sb3",
        sb3_threads: int = 1, sb3_pixel_batch: int = 64, sb3_vector_batch: int = 256,
        sb3_windows: int = 5, resolution_batches: tuple[int, ...] = (64, 128)) -> dict[str, Any]:
    """Measure, write the JSON to `out_path` (when given) and return it. Batch sizes: a
    tuple, or one int. parts: "ours" (our configurations), "sb3" (ours against SB3's TD3,
    on `sb3_threads` threads), "resolution" (the pixel recipe at 120 x 160, 60 x 80 and 64 x 64,
    on `sb3_threads` threads, batches `resolution_batches`) or a comma list; without SB3 installed (the dev extra) the default
    skips its part and says so, and parts=sb3 fails."""
    wanted = set(parts.split(","))
    if not wanted or not wanted <= {"ours", "sb3", "resolution"}:
        raise ValueError(f"parts={parts!r}: a comma list of ours, sb3, resolution")
    result: dict[str, Any] = {
        "what": "TD3 gradient updates per second on random batches (no env, no sampling)",
        "machine": {"processor": platform.processor() or platform.machine(),
                    "cpu_count": os.cpu_count(), "torch": torch.__version__, "device": device,
                    "cpu_capability": torch.backends.cpu.get_cpu_capability(),
                    "native_bf16": native_bf16(device)},
    }
    if "ours" in wanted:
        torch.set_num_threads(num_threads or os.cpu_count() or 1)
        result.update(_ours(device, _batches(pixel_batches), _batches(vector_batches)))
        # Where the earlier JSON had it; the SB3 rows carry their own thread count.
        result["machine"]["torch_threads"] = result.pop("torch_threads")
    if "sb3" in wanted:
        result["vs_sb3"] = vs_sb3(device, sb3_threads, sb3_pixel_batch, sb3_vector_batch,
                                  sb3_windows, required=wanted == {"sb3"})
    if "resolution" in wanted:
        result["resolution"] = resolution(device, sb3_threads, _batches(resolution_batches))
    if out_path is not None:
        write_text(out_path, json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    import sys

    run(sys.argv[1] if len(sys.argv) > 1 else "benchmark_agent.json")
