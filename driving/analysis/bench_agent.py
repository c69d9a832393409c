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
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import time
from typing import Any

import numpy as np
import torch

from driving.agents.device import native_bf16
from driving.agents.td3 import TD3Agent
from driving.analysis.machine import loadavg
from driving.files import write_text
from driving.training.replay import Batch, ReplayBuffer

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


def run(out_path: str | os.PathLike | None = None, device: str = "cpu",
        num_threads: int | None = None, pixel_batches: tuple[int, ...] = (64, 256),
        vector_batches: tuple[int, ...] = (64, 256)) -> dict[str, Any]:
    """Measure, write the JSON to `out_path` (when given) and return it. Batch sizes: a
    tuple, or one int."""
    torch.set_num_threads(num_threads or os.cpu_count() or 1)
    pixel_batches, vector_batches = (tuple(b) if isinstance(b, tuple | list) else (int(b),)
                                     for b in (pixel_batches, vector_batches))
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
    result = {
        "what": "TD3 gradient updates per second on random batches (no env, no sampling)",
        "machine": {"processor": platform.processor() or platform.machine(),
                    "cpu_count": os.cpu_count(), "torch_threads": torch.get_num_threads(),
                    "torch": torch.__version__, "device": device,
                    "cpu_capability": torch.backends.cpu.get_cpu_capability(),
                    "native_bf16": native_bf16(device)},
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
    if out_path is not None:
        write_text(out_path, json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    import sys

    run(sys.argv[1] if len(sys.argv) > 1 else "benchmark_agent.json")
