"""Autoencoder speed: pretraining images/s and `encode` frames/s, fp32 vs bf16 x channels_last.

    python scripts/benchmark.py autoencoder
    python scripts/benchmark.py autoencoder threads=2 batch_size=128

Random uint8 frames (speed does not depend on content). Every figure carries
/proc/loadavg read before and right after it, and the bf16 / channels_last variants are
also given as ratios to fp32 measured in the same run: the machine is shared, so
absolute numbers drift with the load while same-run ratios mostly do not.
"""

from __future__ import annotations

import platform
import time
from typing import Any

import numpy as np
import torch

from autoencoder.model import ConvAutoencoder, to_input
from autoencoder.pretrain import train_step
from driving.analysis.machine import loadavg

VARIANTS = {"fp32": (False, False), "fp32_channels_last": (False, True),
            "bf16": (True, False), "bf16_channels_last": (True, True)}



def _rate(fn, items: int, repeats: int) -> float:
    fn()  # warm-up: one-time kernel selection and allocation
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return items * repeats / (time.perf_counter() - start)



def _figure(fn, items: int, repeats: int) -> dict:
    """A rate of `fn` with /proc/loadavg read before it and right after it."""
    before = loadavg()
    rate = _rate(fn, items, repeats)
    return {"value": round(rate, 1), "loadavg_before": before, "loadavg": loadavg()}

def run(threads: int = 1, batch_size: int = 64, train_steps: int = 4, encode_batch: int = 256,
        encode_repeats: int = 3, single_repeats: int = 200, height: int = 120,
        width: int = 160) -> dict[str, Any]:
    torch.set_num_threads(int(threads))
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    shape = (height, width, 3)
    frames = torch.from_numpy(rng.integers(0, 256, (batch_size, *shape), dtype=np.uint8))
    batch = rng.integers(0, 256, (encode_batch, *shape), dtype=np.uint8)
    single = batch[0]
    out: dict[str, Any] = {"suite": "autoencoder", "torch": torch.__version__,
                           "cpu": platform.processor() or platform.machine(), "threads": threads,
                           "frame": list(shape), "train_batch": batch_size,
                           "encode_batch": encode_batch, "pretrain_images_per_s": {},
                           "encode_frames_per_s": {}, "encode_single_frame_per_s": {}}
    for name, (bf16, channels_last) in VARIANTS.items():
        model = ConvAutoencoder(shape)
        if channels_last:
            model = model.to(memory_format=torch.channels_last)
        optimizer = torch.optim.Adam(model.parameters(), lr=2e-4)
        out["pretrain_images_per_s"][name] = _figure(
            lambda m=model, o=optimizer, b=bf16, c=channels_last: train_step(m, o, frames, b, c),
            batch_size, train_steps)
        model.eval()
        out["encode_frames_per_s"][name] = _figure(
            lambda m=model, b=bf16, c=channels_last: m.encode(batch, bf16=b, channels_last=c),
            encode_batch, encode_repeats)
        out["encode_single_frame_per_s"][name] = _figure(
            lambda m=model, b=bf16, c=channels_last: m.encode(single, bf16=b, channels_last=c),
            1, single_repeats)
    # What EncodeObservation runs per env step: BatchNorm folded into the convs, inference mode.
    model = ConvAutoencoder(shape).eval()
    fused = model.inference_encoder()

    def fused_single():
        with torch.inference_mode():
            fused(to_input(torch.from_numpy(single)[None], channels_last=True))

    out["encode_single_frame_per_s"]["fused_bn_channels_last"] = _figure(fused_single, 1,
                                                                         single_repeats)
    for key in ("pretrain_images_per_s", "encode_frames_per_s", "encode_single_frame_per_s"):
        base = out[key]["fp32"]["value"]
        out[key.replace("_per_s", "_ratio_to_fp32")] = {
            name: round(v["value"] / base, 2) for name, v in out[key].items() if name != "fp32"}
    out["embedding_dim"] = ConvAutoencoder(shape).embedding_dim
    return out
