"""Frame shards: uint8 `.npz` files of camera frames with per-frame metadata.

Layout of a collection folder (scripts/collect_frames.py writes it):

    manifest.json             the collection's settings (a resume must match them)
    train/shard_00000.npz     frames [N, H, W, 3] uint8, map [N] str, pose [N, 3]
    val/shard_00004.npz       (x, y, heading), lane [N, 3] (dist, dot_dir, angle; NaN
    ...                       off the lane), tile [N, 2] (-1 off the map), source [N]

Shards are numbered across the collection and each one goes wholly to one split
(`split_of`), so train and validation frames never come from the same stretch
of driving. A shard is written to a temporary file and renamed into place, so a
file named `shard_*.npz` is complete when written; reading one that was damaged
since (truncated, emptied, overwritten) raises ShardError naming the file, and a
resumed collection checks every shard it would keep (`complete_shards`).
"""

from __future__ import annotations

import json
import logging
import os
import zipfile
import zlib
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from driving.files import atomic_write, write_text

log = logging.getLogger(__name__)

SPLITS = ("train", "val")
FIELDS = ("frames", "map", "pose", "lane", "tile", "source")
MANIFEST = "manifest.json"


class ShardError(OSError):
    """A frame shard that cannot be read or does not hold what it should."""


def split_of(shard: int, val_fraction: float) -> str:
    """'val' for an evenly spread val_fraction of shard numbers (0.2: 4, 9, 14, ...)."""
    if not 0.0 <= val_fraction < 1.0:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
    return "val" if int((shard + 1) * val_fraction) > int(shard * val_fraction) else "train"


def shard_path(root: str | os.PathLike, shard: int, val_fraction: float) -> Path:
    return Path(root) / split_of(shard, val_fraction) / f"shard_{shard:05d}.npz"


def write_shard(path: str | os.PathLike, **arrays: np.ndarray) -> Path:
    """Write one shard atomically (temp file in the same folder, fsync, rename)."""
    missing = [k for k in FIELDS if k not in arrays]
    if missing:
        raise ValueError(f"shard {path}: missing fields {missing}")
    n = len(arrays["frames"])
    if arrays["frames"].dtype != np.uint8 or arrays["frames"].ndim != 4:
        raise ValueError(f"shard {path}: frames must be uint8 [N, H, W, C], got "
                         f"{arrays['frames'].dtype} {arrays['frames'].shape}")
    bad = {k: len(v) for k, v in arrays.items() if len(v) != n}
    if bad:
        raise ValueError(f"shard {path}: {n} frames but field lengths {bad}")
    # Rendered frames compress about 5x and decompress at ~6,000 frames/s.
    return atomic_write(path, lambda f: np.savez_compressed(f, **arrays))


def read_shard(path: str | os.PathLike, frames: bool = True) -> dict[str, np.ndarray]:
    """A shard's arrays (frames left out when frames=False: the metadata is small).

    ShardError naming the file where it is empty, truncated, corrupt (a zip CRC or
    zlib error while inflating) or lacks a field.
    """
    try:
        loaded = np.load(path, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):  # a .npy saved under the shard's name
            raise ShardError(f"frame shard {path} holds one {type(loaded).__name__}, not the "
                             "npz archive of fields the collector writes; delete it and run the "
                             "collector again to rewrite it")
        with loaded as z:
            missing = [k for k in FIELDS if k not in z.files]
            if missing:
                raise ShardError(f"frame shard {path} lacks fields {missing}; delete it and run "
                                 "the collector again to rewrite it")
            return {k: z[k] for k in z.files if frames or k != "frames"}
    except ShardError:
        raise
    # np.load raises EOFError on an empty file, BadZipFile on a truncated one,
    # zlib.error or BadZipFile (bad CRC) on damaged compressed data.
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error) as err:
        raise ShardError(f"frame shard {path} is unreadable ({type(err).__name__}: {err}); "
                         "delete it and run the collector again to rewrite it") from err


def check_shard(path: str | os.PathLike, frames: int | None = None,
                frame_shape: Sequence[int] | None = None) -> None:
    """Read the whole shard at `path` (so every CRC is checked) and check that it holds
    `frames` frames of `frame_shape` [H, W, C] in uint8, with every field that long.

    ShardError naming the file and what is wrong otherwise.
    """
    _check_arrays(path, read_shard(path), frames, frame_shape)


def _check_arrays(path: str | os.PathLike, shard: dict[str, np.ndarray], frames: int | None = None,
                  frame_shape: Sequence[int] | None = None) -> None:
    images = shard["frames"]
    if images.dtype != np.uint8 or images.ndim != 4:
        raise ShardError(f"frame shard {path}: frames are {images.dtype} {images.shape}, "
                         "not uint8 [N, H, W, C]")
    if frames is not None and len(images) != frames:
        raise ShardError(f"frame shard {path} holds {len(images)} frames, the manifest "
                         f"says {frames}")
    if frame_shape is not None and list(images.shape[1:]) != list(frame_shape):
        raise ShardError(f"frame shard {path} holds frames of shape {list(images.shape[1:])}, "
                         f"the manifest says {list(frame_shape)}")
    lengths = {k: len(v) for k, v in shard.items() if len(v) != len(images)}
    if lengths:
        raise ShardError(f"frame shard {path}: {len(images)} frames but field lengths {lengths}")


def remove_partial(root: str | os.PathLike) -> list[Path]:
    """Delete temporary files an interrupted writer left behind; return them."""
    left = [p for split in SPLITS for p in (Path(root) / split).glob(".shard_*.tmp")]
    for p in left:
        p.unlink()
    return left


def read_manifest(root: str | os.PathLike) -> dict | None:
    """The settings `write_manifest` recorded under `root`, or None where there are none."""
    path = Path(root) / MANIFEST
    if not path.exists():
        return None
    try:
        manifest = json.loads(path.read_text())
    except ValueError as err:
        raise ValueError(f"{path} is not valid JSON ({err}): restore it or start a new "
                         "out_dir") from err
    if not isinstance(manifest, dict):
        raise ValueError(f"{path} holds a JSON {type(manifest).__name__}, not the object of "
                         "settings the collector writes: restore it or start a new out_dir")
    return manifest


def _expected_frames(manifest: dict | None, shard: int) -> int | None:
    if not manifest or "total_frames" not in manifest or "shard_size" not in manifest:
        return None
    total, size = int(manifest["total_frames"]), int(manifest["shard_size"])
    return max(0, min(size, total - shard * size))


def complete_shards(root: str | os.PathLike, val_fraction: float, verify: bool = True) -> int:
    """How many shards, counting from 0, are complete (a collection resumes after them).

    With verify, each shard is read whole and checked against the manifest's frame
    count and frame shape (where there is a manifest); the first bad one counts as
    missing, with a warning naming it and why, so that the collector rewrites it
    (and, since shards are deterministic, the ones after it) rather than keeping a
    shard that was overwritten or cut short.
    """
    manifest = read_manifest(root)
    frame_shape = (manifest or {}).get("frame_shape")
    k = 0
    while (path := shard_path(root, k, val_fraction)).is_file():
        expected = _expected_frames(manifest, k)
        if expected == 0:
            break  # past the collection's last shard
        if verify:
            try:
                check_shard(path, expected, frame_shape)
            except ShardError as err:
                log.warning("%s; collecting it again from shard %d on", err, k)
                return k
        k += 1
    return k


def list_shards(root: str | os.PathLike, split: str) -> list[Path]:
    if split not in SPLITS:
        raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
    return sorted((Path(root) / split).glob("shard_*.npz"))


def write_manifest(root: str | os.PathLike, settings: dict) -> None:
    """Record the collection's settings; a resume with other settings is an error."""
    root = Path(root)
    path = root / MANIFEST
    old = read_manifest(root)
    if old is not None:
        diff = {k: (old.get(k), v) for k, v in settings.items() if old.get(k) != v}
        if diff:
            raise ValueError(f"{root} holds a collection made with other settings {diff} "
                             "(old, new): use another out_dir or the old settings")
        return
    write_text(path, json.dumps(settings, indent=2))


class FrameDataset(Dataset):
    """All frames of one split in memory, uint8 (a 120 x 160 frame is 57.6 kB).

    Items are uint8 tensors [H, W, C]; `__getitems__` gathers a whole batch in
    one indexing call (a DataLoader uses it). `frames` is the whole split as one
    uint8 tensor [N, H, W, C], for loops that index it directly.
    """

    def __init__(self, root: str | os.PathLike, split: str = "train",
                 max_frames: int | None = None, canonical: bool = False):
        """canonical: also load each frame's plain-look rendering (`self.canonical`, the same
        shape; shards collected with collect.canonical=true), an error naming the shard where
        it is missing."""
        self.root = Path(root)
        self.split = split
        shards = list_shards(root, split)
        if not shards:
            raise FileNotFoundError(f"no {split} shards under {self.root / split} "
                                    "(run scripts/collect_frames.py collect.out_dir=...)")
        parts, meta, count, plain = [], {k: [] for k in FIELDS if k != "frames"}, 0, []
        for p in shards:
            shard = read_shard(p)
            _check_arrays(p, shard)  # misaligned lane targets would skew the probe and the head
            take = len(shard["frames"]) if max_frames is None else min(len(shard["frames"]),
                                                                       max_frames - count)
            parts.append(shard["frames"][:take])
            if canonical:
                if "canonical" not in shard or shard["canonical"].shape != shard["frames"].shape:
                    raise ShardError(f"frame shard {p} has no canonical frames of its frames' shape "
                                     "(collect with collect.canonical=true for pretrain.target=canonical)")
                plain.append(shard["canonical"][:take])
            for k in meta:
                meta[k].append(shard[k][:take])
            count += take
            if max_frames is not None and count >= max_frames:
                break
        shapes = {tuple(p.shape[1:]) for p in parts}
        if len(shapes) != 1:
            raise ValueError(f"shards under {self.root / split} have frames of several shapes {shapes}")
        self.frames = torch.from_numpy(np.concatenate(parts))
        self.canonical = torch.from_numpy(np.concatenate(plain)) if canonical else None
        self.meta = {k: np.concatenate(v) for k, v in meta.items()}
        self.frame_shape = tuple(self.frames.shape[1:])

    def __len__(self) -> int:
        return len(self.frames)

    def __getitem__(self, index: int) -> torch.Tensor:
        return self.frames[index]

    def __getitems__(self, indices: Sequence[int]) -> torch.Tensor:
        return self.frames[torch.as_tensor(indices)]


def batches(n: int, batch_size: int, generator: torch.Generator | None = None,
            shuffle: bool = True, drop_last: bool = False) -> Iterator[torch.Tensor]:
    """Index batches over range(n)."""
    order = torch.randperm(n, generator=generator) if shuffle else torch.arange(n)
    stop = n - n % batch_size if drop_last else n
    for start in range(0, stop, batch_size):
        yield order[start:start + batch_size]
