"""Pretrain the ConvAutoencoder on collected frames (seed 003, section 4.2).

The paper's recipe: MSE between frame and reconstruction, Adam at 2e-4, 15
epochs. Each epoch logs train and validation loss (train.jsonl / eval.jsonl in
the run folder, the Python log, wandb), writes a grid of validation frames over
their reconstructions to recon/epoch_001.png, epoch_002.png, ..., and keeps
checkpoints/best.pt, the checkpoint with the lowest validation loss so far.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import time
from pathlib import Path
from typing import Any

import imageio.v3 as iio
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torch.nn import functional as F
from tqdm.auto import tqdm
from tqdm.contrib.logging import logging_redirect_tqdm

from autoencoder.data import FrameDataset, batches
from autoencoder.model import ConvAutoencoder, checkpoint_payload, to_input
from driving import checkpoint
from driving.training.logger import Logger

log = logging.getLogger(__name__)


def _autocast(device: torch.device, bf16: bool):
    return torch.autocast(device.type, dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()


def train_step(model: ConvAutoencoder, optimizer: torch.optim.Optimizer, frames: torch.Tensor,
               bf16: bool = False, channels_last: bool = False) -> float:
    """One Adam step on a uint8 batch [N, H, W, C]; returns the batch MSE."""
    x = to_input(frames, channels_last)
    with _autocast(x.device, bf16):
        recon = model(x)
    loss = F.mse_loss(recon.float(), x)
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    optimizer.step()
    return float(loss.detach())


@torch.no_grad()
def evaluate(model: ConvAutoencoder, frames: torch.Tensor, batch_size: int, device: torch.device,
             bf16: bool = False, channels_last: bool = False) -> float:
    """Mean per-pixel MSE over `frames` (uint8 [N, H, W, C]) with BatchNorm frozen."""
    was_training = model.training
    model.eval()
    total = 0.0
    for start in range(0, len(frames), batch_size):
        x = to_input(frames[start:start + batch_size].to(device), channels_last)
        with _autocast(device, bf16):
            recon = model(x)
        total += float(F.mse_loss(recon.float(), x, reduction="sum"))
    model.train(was_training)
    return total / (len(frames) * int(np.prod(frames.shape[1:])))


@torch.no_grad()
def reconstruction_grid(model: ConvAutoencoder, frames: torch.Tensor, device: torch.device,
                        columns: int = 8) -> np.ndarray:
    """uint8 image: rows of frames, each over its reconstruction, a 2-pixel gap between."""
    was_training = model.training
    model.eval()
    recon = model(to_input(frames.to(device)))
    model.train(was_training)
    recon = (recon.clamp(0, 1) * 255).round().byte().permute(0, 2, 3, 1).cpu().numpy()
    originals = frames.cpu().numpy()
    n, h, w, c = originals.shape
    rows = math.ceil(n / columns)
    gap = 2
    grid = np.full((rows * (2 * h + gap) + (rows - 1) * 2 * gap, columns * (w + gap) - gap, c), 255,
                   np.uint8)
    for k in range(n):
        r, col = divmod(k, columns)
        top, left = r * (2 * h + 3 * gap), col * (w + gap)
        grid[top:top + h, left:left + w] = originals[k]
        grid[top + h + gap:top + 2 * h + gap, left:left + w] = recon[k]
    return grid


def _pick(n: int, count: int, seed: int) -> torch.Tensor:
    return torch.from_numpy(np.sort(np.random.default_rng(seed).choice(n, min(n, count), replace=False)))


def train_epoch(model, optimizer, frames_all, bar, device, bf16: bool, channels_last: bool
                ) -> tuple[float, int, float]:
    """One pass over the batches `bar` yields: (mean train MSE, images seen, seconds)."""
    model.train()
    started, seen, loss_sum = time.perf_counter(), 0, 0.0
    for idx in bar:
        frames = frames_all[idx].to(device, non_blocking=True)
        loss = train_step(model, optimizer, frames, bf16, channels_last)
        seen += len(idx)
        loss_sum += loss * len(idx)
        bar.set_postfix(loss=f"{loss:.5f}", img_s=f"{seen / (time.perf_counter() - started):.0f}")
    bar.close()
    return loss_sum / max(seen, 1), seen, time.perf_counter() - started


def pretrain(cfg: DictConfig, run_dir: str | os.PathLike) -> dict[str, Any]:
    """Train on cfg.pretrain.data_dir; return the per-epoch losses and the best checkpoint."""
    p = cfg.pretrain
    run_dir = Path(run_dir)
    (run_dir / "recon").mkdir(parents=True, exist_ok=True)
    if p.num_threads:
        torch.set_num_threads(int(p.num_threads))
    torch.manual_seed(int(cfg.seed))
    device = torch.device(str(cfg.device))
    train_set = FrameDataset(p.data_dir, "train", p.get("max_train_frames"))
    val_set = FrameDataset(p.data_dir, "val", p.get("max_val_frames"))
    if train_set.frame_shape != val_set.frame_shape:
        raise ValueError(f"{p.data_dir}: train frames {train_set.frame_shape} but validation "
                         f"frames {val_set.frame_shape}")
    log.info("data %s: %d train, %d validation frames of %s", p.data_dir, len(train_set),
             len(val_set), "x".join(map(str, train_set.frame_shape)))
    model = ConvAutoencoder(train_set.frame_shape, p.channels).to(device)
    bf16, channels_last = bool(p.bf16), bool(p.channels_last)
    if channels_last:
        model = model.to(memory_format=torch.channels_last)
    optimizer = torch.optim.Adam(model.parameters(), lr=float(p.lr))
    config = OmegaConf.to_container(cfg, resolve=True)
    logger = Logger(run_dir, cfg.logger, config)
    grid_frames = val_set.frames[_pick(len(val_set), int(p.grid_frames), int(cfg.seed))]
    generator = torch.Generator().manual_seed(int(cfg.seed))
    batch_size, epochs = int(p.batch_size), int(p.epochs)
    best_path = run_dir / "checkpoints" / "best.pt"
    history: list[dict[str, float]] = []
    best = math.inf
    with logging_redirect_tqdm():
        for epoch in range(1, epochs + 1):
            bar = tqdm(batches(len(train_set), batch_size, generator, drop_last=len(train_set) > batch_size),
                       total=len(train_set) // batch_size or 1, desc=f"epoch {epoch}/{epochs}",
                       unit="batch", disable=not p.progress, leave=False)
            train_loss, seen, train_time = train_epoch(model, optimizer, train_set.frames, bar, device,
                                                       bf16, channels_last)
            val_loss = evaluate(model, val_set.frames, int(p.eval_batch_size), device, bf16,
                                channels_last)
            record = {"epoch": epoch, "loss": train_loss, "val_loss": val_loss,
                      "images_per_s": seen / train_time, "epoch_s": train_time}
            history.append(record)
            logger.log("train", {"loss": train_loss, "images_per_s": seen / train_time,
                                 "epoch_s": train_time}, step=epoch)
            logger.log("eval", {"val_loss": val_loss}, step=epoch)
            grid = reconstruction_grid(model, grid_frames, device, int(p.grid_columns))
            iio.imwrite(run_dir / "recon" / f"epoch_{epoch:03d}.png", grid)
            improved = val_loss < best
            if improved:
                best = val_loss
                checkpoint.save(best_path, checkpoint_payload(
                    model, config, epoch=epoch, val_loss=val_loss, train_loss=train_loss))
            log.info("epoch %d/%d: train MSE %.6f, val MSE %.6f%s, %.0f images/s", epoch, epochs,
                     train_loss, val_loss, " (best)" if improved else "", seen / train_time)
    logger.close()
    return {"history": history, "best_val_loss": best, "checkpoint": str(best_path),
            "train_frames": len(train_set), "val_frames": len(val_set)}
