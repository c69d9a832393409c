"""Pretrain the ConvAutoencoder on collected frames (seed 003, section 4.2).

The paper's recipe: MSE between frame and reconstruction, Adam at 2e-4, 15
epochs. Each epoch logs train and validation loss (train.jsonl / eval.jsonl in
the run folder, the Python log, wandb), writes a grid of validation frames over
their reconstructions to recon/epoch_001.png, epoch_002.png, ..., and keeps
checkpoints/best.pt, the checkpoint with the lowest validation loss so far.
"""

from __future__ import annotations

import contextlib
import json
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
from tqdm.contrib.logging import logging_redirect_tqdm

from autoencoder.data import FrameDataset, batches
from autoencoder.model import ConvAutoencoder, checkpoint_payload, lane_targets, to_input
from driving import checkpoint
from driving.agents.device import use_bf16
from driving.files import FolderLock, write_text
from driving.progress import bar as progress_bar
from driving.training.logger import Logger

log = logging.getLogger(__name__)


def _autocast(device: torch.device, bf16: bool):
    return torch.autocast(device.type, dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()


def lane_loss(pred: torch.Tensor | None, targets: torch.Tensor | None,
              mask: torch.Tensor | None, reduction: str = "mean") -> torch.Tensor:
    """MSE of the lane head over the frames that have a lane pose (0 without a head)."""
    if pred is None or targets is None or not bool(mask.any()):
        return torch.zeros(())
    err = (pred.float()[mask] - targets[mask]).square().mean(dim=1)
    return err.sum() if reduction == "sum" else err.mean()


def _target(model: ConvAutoencoder, x: torch.Tensor, targets: torch.Tensor | None,
            channels_last: bool) -> torch.Tensor:
    """What the reconstruction of input x is compared with: uint8 `targets` where given (the
    canonical look), else x; after the model's input normalisation either way."""
    return model.target(x if targets is None else to_input(targets, channels_last))


def train_step(model: ConvAutoencoder, optimizer: torch.optim.Optimizer, frames: torch.Tensor,
               bf16: bool = False, channels_last: bool = False, lane: tuple | None = None,
               lane_weight: float = 0.0, targets: torch.Tensor | None = None) -> float:
    """One Adam step on a uint8 batch [N, H, W, C]; returns the batch MSE.

    targets: uint8 frames to reconstruct instead of the input (the canonical look); None:
    the input itself.

    lane: (targets, mask) of lane_targets for the batch; with lane_weight > 0 and a model
    with a lane head, lane_weight * the head's MSE is added to the reconstruction MSE.
    """
    x = to_input(frames, channels_last)
    with _autocast(x.device, bf16):
        recon, pred = model.reconstruct(x)
    loss = F.mse_loss(recon.float(), _target(model, x, targets, channels_last))
    total = loss
    if lane_weight > 0 and lane is not None:
        total = loss + lane_weight * lane_loss(pred, *lane)
    optimizer.zero_grad(set_to_none=True)
    total.backward()
    optimizer.step()
    return float(loss.detach())


@torch.no_grad()
def evaluate(model: ConvAutoencoder, frames: torch.Tensor, batch_size: int, device: torch.device,
             bf16: bool = False, channels_last: bool = False,
             targets: torch.Tensor | None = None) -> float:
    """Mean per-pixel MSE over `frames` (uint8 [N, H, W, C]) with BatchNorm frozen, against
    `targets` (the same shape) where given."""
    was_training = model.training
    model.eval()
    total = 0.0
    for start in range(0, len(frames), batch_size):
        x = to_input(frames[start:start + batch_size].to(device), channels_last)
        batch_targets = None if targets is None else targets[start:start + batch_size].to(device)
        with _autocast(device, bf16):
            recon = model(x)
        total += float(F.mse_loss(recon.float(), _target(model, x, batch_targets, channels_last),
                                  reduction="sum"))
    model.train(was_training)
    return total / (len(frames) * int(np.prod(frames.shape[1:])))


@torch.no_grad()
def reconstruction_grid(model: ConvAutoencoder, frames: torch.Tensor, device: torch.device,
                        columns: int = 8) -> np.ndarray:
    """uint8 image: rows of frames, each over its reconstruction, a 2-pixel gap between (with
    an input normalisation, the normalised frames: what the reconstruction is compared with)."""
    was_training = model.training
    model.eval()
    x = to_input(frames.to(device))
    recon = model(x)
    model.train(was_training)

    def image(t: torch.Tensor) -> np.ndarray:
        return (t.clamp(0, 1) * 255).round().byte().permute(0, 2, 3, 1).cpu().numpy()

    recon = image(recon)
    originals = frames.cpu().numpy() if model.input_norm == "none" else image(model.target(x))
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


def lane_probe(model: ConvAutoencoder, train: FrameDataset, val: FrameDataset, frames: int,
               seed: int, ridge: float = 1e-2) -> dict[str, float]:
    """How much lane pose a linear read-out of the frozen embedding recovers: ridge regression
    from standardised embeddings of `frames` train frames to (dist, angle), R^2 on as many
    validation frames. The autoencoder's lane head is not used: this measures the embedding."""
    out = {}
    data = {}
    for name, split in (("train", train), ("val", val)):
        idx = _pick(len(split), frames, seed)
        lane = split.meta["lane"][idx.numpy()]
        keep = np.isfinite(lane[:, 0]) & np.isfinite(lane[:, 2])
        codes = model.encode(split.frames[idx][torch.from_numpy(keep)].numpy())
        data[name] = (codes.astype(np.float64), lane[keep][:, [0, 2]].astype(np.float64))
    x, y = data["train"]
    mean, std = x.mean(0), x.std(0) + 1e-6
    xs = np.c_[(x - mean) / std, np.ones(len(x))]
    w = np.linalg.solve(xs.T @ xs + ridge * len(x) * np.eye(xs.shape[1]), xs.T @ y)
    xv, yv = data["val"]
    pred = np.c_[(xv - mean) / std, np.ones(len(xv))] @ w
    for k, name in enumerate(("dist", "angle")):
        resid = ((yv[:, k] - pred[:, k]) ** 2).sum()
        total = ((yv[:, k] - yv[:, k].mean()) ** 2).sum()
        out[f"probe_r2_{name}"] = float(1 - resid / total) if total > 0 else math.nan
    return out


def _pick(n: int, count: int, seed: int) -> torch.Tensor:
    return torch.from_numpy(np.sort(np.random.default_rng(seed).choice(n, min(n, count), replace=False)))


def train_epoch(model, optimizer, frames_all, bar, device, bf16: bool, channels_last: bool,
                lanes: tuple | None = None, lane_weight: float = 0.0,
                targets_all: torch.Tensor | None = None) -> tuple[float, int, float]:
    """One pass over the batches `bar` yields: (mean train MSE, images seen, seconds)."""
    model.train()
    started, seen, loss_sum = time.perf_counter(), 0, 0.0
    for idx in bar:
        frames = frames_all[idx].to(device, non_blocking=True)
        lane = None if lanes is None else (lanes[0][idx].to(device), lanes[1][idx].to(device))
        targets = None if targets_all is None else targets_all[idx].to(device, non_blocking=True)
        loss = train_step(model, optimizer, frames, bf16, channels_last, lane, lane_weight, targets)
        seen += len(idx)
        loss_sum += loss * len(idx)
        bar.set_postfix(loss=f"{loss:.5f}", img_s=f"{seen / (time.perf_counter() - started):.0f}")
    bar.close()
    return loss_sum / max(seen, 1), seen, time.perf_counter() - started


def pretrain(cfg: DictConfig, run_dir: str | os.PathLike) -> dict[str, Any]:
    """Train on cfg.pretrain.data_dir; return the per-epoch losses and the best checkpoint.
    One writer per run folder: a second pretraining into it is refused naming the holder."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    lock = FolderLock(run_dir, "run.lock").acquire()
    try:
        return _pretrain(cfg, run_dir)
    finally:
        lock.release()


def _pretrain(cfg: DictConfig, run_dir: Path) -> dict[str, Any]:
    p = cfg.pretrain
    (run_dir / "recon").mkdir(parents=True, exist_ok=True)
    if p.num_threads:
        torch.set_num_threads(int(p.num_threads))
    torch.set_flush_denormal(bool(p.get("flush_denormal", True)))
    torch.manual_seed(int(cfg.seed))
    device = torch.device(str(cfg.device))
    target = str(p.get("target") or "frame")
    if target not in ("frame", "canonical"):
        raise ValueError(f"pretrain.target must be frame or canonical, got {target!r}")
    canonical = target == "canonical"
    train_set = FrameDataset(p.data_dir, "train", p.get("max_train_frames"), canonical)
    val_set = FrameDataset(p.data_dir, "val", p.get("max_val_frames"), canonical)
    if train_set.frame_shape != val_set.frame_shape:
        raise ValueError(f"{p.data_dir}: train frames {train_set.frame_shape} but validation "
                         f"frames {val_set.frame_shape}")
    log.info("data %s: %d train, %d validation frames of %s", p.data_dir, len(train_set),
             len(val_set), "x".join(map(str, train_set.frame_shape)))
    lane_weight = float(p.get("lane_head_weight") or 0.0)
    model = ConvAutoencoder(train_set.frame_shape, p.channels, lane_head=lane_weight > 0,
                            input_norm=str(p.get("input_norm") or "none")).to(device)
    lanes = lane_targets(train_set.meta["lane"]) if lane_weight > 0 else None
    bf16, channels_last = use_bf16(p.bf16, device, "pretrain.bf16"), bool(p.channels_last)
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
            bar = progress_bar(batches(len(train_set), batch_size, generator, drop_last=len(train_set) > batch_size),
                       total=len(train_set) // batch_size or 1, desc=f"epoch {epoch}/{epochs}",
                       unit="batch", disable=not p.progress, leave=False)
            train_loss, seen, train_time = train_epoch(model, optimizer, train_set.frames, bar, device,
                                                       bf16, channels_last, lanes, lane_weight,
                                                       train_set.canonical)
            val_loss = evaluate(model, val_set.frames, int(p.eval_batch_size), device, bf16,
                                channels_last, val_set.canonical)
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
    probe = {}
    if int(p.get("probe_frames") or 0) > 0 and best_path.exists():
        from autoencoder.model import load_autoencoder

        probe = lane_probe(load_autoencoder(best_path, device), train_set, val_set,
                           int(p.probe_frames), int(cfg.seed))
        write_text(run_dir / "probe.json", json.dumps(probe, indent=1))
        log.info("linear lane probe of the best encoder: R^2 dist %.3f, angle %.3f",
                 probe["probe_r2_dist"], probe["probe_r2_angle"])
    logger.close()
    return {"history": history, "best_val_loss": best, "checkpoint": str(best_path),
            "train_frames": len(train_set), "val_frames": len(val_set), **probe}
