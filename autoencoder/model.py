"""ConvAutoencoder: the paper's Table 2 (seed 003, section 3.3.2).

Encoder: five blocks of conv 3x3 (padding 1), BatchNorm, ReLU and a 2x2 max-pool,
with channels 3 -> 8 -> 16 -> 16 -> 32 -> 32. Table 2 prints the pooling stride as
1, which would keep 120 x 160 at 120 x 160 (or shrink it by one pixel a block) and
could not give the paper's 480-float embedding; stride 2 does: 120 x 160 -> 60 x 80
-> 30 x 40 -> 15 x 20 -> 7 x 10 -> 3 x 5, and 32 x 3 x 5 = 480. So the pools here
have stride 2 (floor mode, as PyTorch's default).

Decoder: the mirror image. Each step max-unpools with the indices and the input
size of the matching encoder pool (3 x 5 -> 7 x 10, 7 x 10 -> 15 x 20, ...: the odd
sizes that floor pooling dropped come back), then a conv 3x3 block that walks the
channels back down, 32 -> 32 -> 16 -> 16 -> 8 -> 3. The hidden decoder convs have
BatchNorm and ReLU as the table says; the last one ends in a sigmoid instead,
because the target is an image in [0, 1] and BatchNorm + ReLU on the output would
renormalise and clip it.

Input normalisation (input_norm="grey_world", an option; the paper has none): each frame's
channels are scaled so that their means are GREY_WORLD_MEAN (clipped to [0, 1]) before the
encoder, and the reconstruction target is that normalised frame. A light's intensity and
colour, a tinted ground and a camera's gain multiply each channel, so they cancel: the
classic grey-world white balance, inside the model so that pretraining, the probe and the
env wrapper all see the same input. It is stored in the checkpoint.

After pretraining only the encoder is used: `encode(frames_uint8)` maps uint8
HxWx3 frames to float32 [N, embedding_dim] in frozen, batched, no-grad calls.
Sizes come from a dummy forward pass, never from a table.
"""

from __future__ import annotations

import contextlib
import copy
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

TABLE2_CHANNELS = (8, 16, 16, 32, 32)
INPUT_NORMS = ("none", "grey_world")
GREY_WORLD_MEAN = 0.4


class GreyWorld(nn.Module):
    """[N, C, H, W] in [0, 1] -> each image's channels scaled to mean GREY_WORLD_MEAN, clipped."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        mean = x.mean(dim=(2, 3), keepdim=True).clamp_min(1e-3)
        return (x * (GREY_WORLD_MEAN / mean)).clamp_(0.0, 1.0)


def _conv_block(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 3, padding=1), nn.BatchNorm2d(c_out),
                         nn.ReLU(inplace=True))


class ConvAutoencoder(nn.Module):
    """Table 2's convolutional autoencoder; the embedding is the flattened last pool."""

    def __init__(self, input_shape: Sequence[int] = (120, 160, 3),
                 channels: Sequence[int] = TABLE2_CHANNELS, lane_head: bool = False,
                 input_norm: str = "none"):
        super().__init__()
        if input_norm not in INPUT_NORMS:
            raise ValueError(f"input_norm must be one of {INPUT_NORMS}, got {input_norm!r}")
        self.input_norm = input_norm
        self.normalize = GreyWorld() if input_norm == "grey_world" else nn.Identity()
        height, width, in_channels = (int(v) for v in input_shape)
        self.input_shape = (height, width, in_channels)
        self.channels = tuple(int(c) for c in channels)
        widths = (in_channels, *self.channels)
        if min(height, width) < 2 ** len(self.channels):
            raise ValueError(f"input {height} x {width} is too small for {len(self.channels)} "
                             f"2x2 pools (need at least {2 ** len(self.channels)} pixels a side)")
        pairs = list(zip(widths[:-1], widths[1:], strict=True))
        self.encoder = nn.ModuleList(_conv_block(a, b) for a, b in pairs)
        # Mirror: each hidden decoder conv maps an encoder block's output width to its input.
        decoder = [_conv_block(b, a) for a, b in pairs[1:]][::-1]
        decoder.append(nn.Sequential(nn.Conv2d(widths[1], in_channels, 3, padding=1), nn.Sigmoid()))
        self.decoder = nn.ModuleList(decoder)
        with torch.no_grad():
            code, _, _ = self._encode(torch.zeros(1, in_channels, height, width), False)
        self.code_shape = tuple(code.shape[1:])
        self.embedding_dim = int(np.prod(self.code_shape))
        # An auxiliary head on the embedding that predicts the lane pose (LANE_TARGETS) during
        # pretraining, so that the embedding must carry it; never used after pretraining.
        self.lane_head = nn.Linear(self.embedding_dim, len(LANE_TARGETS)) if lane_head else None

    def _encode(self, x: torch.Tensor, want_indices: bool):
        indices, sizes = [], []
        for block in self.encoder:
            x = block(x)
            sizes.append(x.shape[-2:])
            if want_indices:
                x, idx = F.max_pool2d(x, 2, 2, return_indices=True)
                indices.append(idx)
            else:
                x = F.max_pool2d(x, 2, 2)
        return x, indices, sizes

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Reconstruct float images [N, C, H, W] in [0, 1] (of the normalised input: `target`)."""
        return self.reconstruct(x)[0]

    def target(self, x: torch.Tensor) -> torch.Tensor:
        """What a reconstruction of x is compared with: x after the input normalisation."""
        return self.normalize(x)

    def reconstruct(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """(reconstruction of target(x), the lane head's prediction [N, 3] or None without a head)."""
        code, indices, sizes = self._encode(self.normalize(x), True)
        y = code
        for block, idx, size in zip(self.decoder, indices[::-1], sizes[::-1], strict=True):
            y = block(F.max_unpool2d(y, idx, 2, 2, output_size=size))
        lane = None if self.lane_head is None else self.lane_head(code.flatten(1))
        return y, lane

    def embed(self, x: torch.Tensor) -> torch.Tensor:
        """Float images [N, C, H, W] in [0, 1] -> embeddings [N, embedding_dim] (with grad)."""
        code, _, _ = self._encode(self.normalize(x), False)
        return code.flatten(1)

    @torch.no_grad()
    def encode(self, frames: np.ndarray | torch.Tensor, batch_size: int = 256,
               bf16: bool = False, channels_last: bool = True) -> np.ndarray | torch.Tensor:
        """uint8 frames [N, H, W, C] (or one [H, W, C]) -> float32 [N, embedding_dim].

        Frozen: BatchNorm uses its running statistics whatever mode the module is in
        (the mode is restored afterwards), and nothing records gradients. Returns a
        NumPy array for NumPy input and a tensor (on the model's device) for a tensor.
        channels_last is the default because it measured faster on CPU, for single
        frames too (scripts/benchmark.py autoencoder).
        """
        as_numpy = not isinstance(frames, torch.Tensor)
        frames_t = torch.from_numpy(np.ascontiguousarray(frames)) if as_numpy else frames
        if frames_t.dtype != torch.uint8:
            raise TypeError(f"encode expects uint8 frames, got {frames_t.dtype}")
        if frames_t.ndim == 3:
            frames_t = frames_t.unsqueeze(0)
        if tuple(frames_t.shape[1:]) != self.input_shape:
            raise ValueError(f"encode expects frames of shape [N, {', '.join(map(str, self.input_shape))}]"
                             f", got {list(frames_t.shape)}")
        device = next(self.parameters()).device
        was_training = self.training
        self.eval()
        out = []
        autocast = (torch.autocast(device.type, dtype=torch.bfloat16) if bf16
                    else contextlib.nullcontext())
        try:
            for start in range(0, frames_t.shape[0], batch_size):
                x = to_input(frames_t[start:start + batch_size].to(device), channels_last)
                with autocast:
                    out.append(self.embed(x).float())
        finally:
            self.train(was_training)
        codes = torch.cat(out) if out else torch.zeros(0, self.embedding_dim, device=device)
        return codes.cpu().numpy() if as_numpy else codes

    def inference_encoder(self, channels_last: bool = True) -> nn.Module:
        """A frozen copy of the encoder for acting: each block's BatchNorm folded into its
        conv (running statistics), then ReLU, pool and flatten. The same embedding as
        `encode` to float rounding (about 1e-6), about 25 % faster on one CPU frame."""
        from torch.nn.utils.fusion import fuse_conv_bn_eval

        layers: list[nn.Module] = [GreyWorld()] if self.input_norm == "grey_world" else []
        for block in self.encoder:
            conv, bn = block[0], block[1]
            layers += [fuse_conv_bn_eval(copy.deepcopy(conv).eval(), copy.deepcopy(bn).eval()),
                       nn.ReLU(inplace=True), nn.MaxPool2d(2, 2)]
        fused = nn.Sequential(*layers, nn.Flatten()).eval().requires_grad_(False)
        return fused.to(memory_format=torch.channels_last) if channels_last else fused

    def model_config(self) -> dict:
        """What rebuilds this module (stored in checkpoints)."""
        return {"input_shape": list(self.input_shape), "channels": list(self.channels),
                "lane_head": self.lane_head is not None, "input_norm": self.input_norm}


LANE_TARGETS = ("lane_dist / 0.1 m", "sin(lane_angle)", "cos(lane_angle)")
LANE_DIST_SCALE = 0.1


def lane_targets(lane: np.ndarray | torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """A shard's lane records [N, 3] (dist, dot_dir, angle; NaN off the lane) -> the lane
    head's targets [N, 3] (dist / 0.1 m, sin angle, cos angle) and the mask of frames that
    have a lane pose [N] (the others do not count)."""
    lane = torch.as_tensor(lane, dtype=torch.float32)
    dist, angle = lane[:, 0], lane[:, 2]
    mask = torch.isfinite(dist) & torch.isfinite(angle)
    dist, angle = torch.nan_to_num(dist), torch.nan_to_num(angle)
    return torch.stack([dist / LANE_DIST_SCALE, torch.sin(angle), torch.cos(angle)], 1), mask


def to_input(frames: torch.Tensor, channels_last: bool = False) -> torch.Tensor:
    """uint8 [N, H, W, C] -> float [N, C, H, W] in [0, 1] (on frames' device)."""
    x = frames.permute(0, 3, 1, 2).float().div_(255.0)
    return x.contiguous(memory_format=torch.channels_last if channels_last else torch.contiguous_format)


class CheckpointMismatch(ValueError):
    """An autoencoder checkpoint that does not fit the frames it is asked to encode."""


def checkpoint_payload(model: ConvAutoencoder, config: dict | None = None, **extra) -> dict:
    """State dict plus what rebuilds and checks the model; loadable with weights_only=True."""
    return {"state_dict": model.state_dict(), "model": model.model_config(),
            "input_shape": list(model.input_shape), "embedding_dim": model.embedding_dim,
            "config": config or {}, **extra}


def load_autoencoder(path, device: str | torch.device = "cpu",
                     input_shape: Sequence[int] | None = None) -> ConvAutoencoder:
    """Rebuild a pretrained ConvAutoencoder (eval mode, frozen) from a checkpoint file.

    input_shape: the (H, W, C) frames it will encode; a checkpoint trained on
    another size is an error that names the file and both sizes.
    """
    from driving.checkpoint import load

    payload = load(path, map_location=device)
    missing = [k for k in ("state_dict", "model", "input_shape", "embedding_dim") if k not in payload]
    if missing:
        raise CheckpointMismatch(f"autoencoder checkpoint {path}: missing {missing}; is it an "
                                 "autoencoder checkpoint (scripts/pretrain_autoencoder.py)?")
    try:
        trained_on = tuple(int(v) for v in payload["input_shape"])
        channels, lane_head = payload["model"]["channels"], bool(payload["model"].get("lane_head", False))
        input_norm = str(payload["model"].get("input_norm", "none"))  # none before it existed
        if input_norm not in INPUT_NORMS:
            raise ValueError(f"model.input_norm {input_norm!r} is not one of {INPUT_NORMS}")
        if len(trained_on) != 3:
            raise ValueError(f"input_shape {payload['input_shape']!r} is not (H, W, C)")
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise CheckpointMismatch(f"autoencoder checkpoint {path}: its input_shape or model record "
                                 f"is malformed ({type(err).__name__}: {err})") from err
    if input_shape is not None and tuple(int(v) for v in input_shape) != trained_on:
        raise CheckpointMismatch(
            f"autoencoder checkpoint {path} was trained on {trained_on[0]} x {trained_on[1]} x "
            f"{trained_on[2]} frames, but the env gives {' x '.join(str(int(v)) for v in input_shape)}"
            " (set obs.height/obs.width to match, or pretrain on frames of this size)")
    model = ConvAutoencoder(trained_on, channels, lane_head, input_norm)
    if model.embedding_dim != int(payload["embedding_dim"]):
        raise CheckpointMismatch(
            f"autoencoder checkpoint {path} records an embedding of {payload['embedding_dim']} "
            f"floats, but its model gives {model.embedding_dim} at {trained_on[0]} x {trained_on[1]}")
    try:
        model.load_state_dict(payload["state_dict"])
    except RuntimeError as err:
        raise CheckpointMismatch(f"autoencoder checkpoint {path}: weights do not fit the model "
                                 f"{payload['model']}: {err}") from err
    model.to(device).eval().requires_grad_(False)
    return model
