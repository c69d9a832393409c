"""Checkpoints: plain state (tensors, numbers, strings, lists, dicts), never live objects.

Written atomically (a temporary file in the same folder, fsync, os.replace), so a
crash mid-write leaves the previous checkpoint intact. Read with
`torch.load(weights_only=True)`, which is why random-number-generator states are
stored as tensors and lists rather than as pickled objects.

`save` keeps the previous version beside the new one (latest.pt -> latest.prev.pt,
see `previous_path`), and `load_latest` falls back to it with a warning when the
newest is corrupt or missing, so one bad file never leaves nothing to resume from.
A resume checks what it loads: `require_keys` for the payload, `config_mismatch`
for the settings the weights were trained with.
"""

from __future__ import annotations

import contextlib
import logging
import os
import pickle
import random
import reprlib
import struct
import zipfile
import zlib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from driving.files import atomic_write, write_text

__all__ = [
    "CheckpointError", "RESUMABLE_KEYS", "atomic_write", "config_mismatch", "has_checkpoint",
    "load", "load_latest", "previous_path", "require_keys", "rng_state", "save",
    "set_rng_state", "write_text",
]

log = logging.getLogger(__name__)

# What torch.load(weights_only=True) raises on bytes that are not a checkpoint: a
# text file reaches the legacy unpickler (KeyError: 101 for an "e"), YAML an
# IndexError, a truncated zip a RuntimeError, an empty file EOFError.
_UNREADABLE = (RuntimeError, EOFError, OSError, pickle.UnpicklingError, zipfile.BadZipFile,
               ValueError, LookupError, TypeError, AttributeError, struct.error)

# Settings a resumed run may change without changing what it learns or how its best checkpoint
# is chosen: the budget, threads and the loop's overlap, logging, checkpoint and evaluation
# frequency, videos, the device. Not eval's criterion, seed, episode length or env (best.pt's
# score would change its scale), nor train.num_envs (the replay's rings).
RESUMABLE_KEYS = ("train.total_steps", "train.resume", "train.progress", "train.num_threads",
                  "train.render_threads", "train.flush_denormal", "train.overlap",
                  "train.asynchronous", "replay.save", "logger", "eval.every", "eval.episodes",
                  "eval.final_episodes", "eval.video", "eval.video_fps", "eval.video_max_frames",
                  "checkpoint", "device", "algo.device", "hydra")


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be read, or that is not what the reader needs."""


def previous_path(path: str | os.PathLike) -> Path:
    """Where `save` keeps the version before `path`: latest.pt -> latest.prev.pt."""
    path = Path(path)
    return path.with_name(f"{path.stem}.prev{path.suffix}")


def has_checkpoint(path: str | os.PathLike) -> bool:
    """Whether `load_latest(path)` has a file to try: `path` or its previous version."""
    return Path(path).is_file() or previous_path(path).is_file()


def save(path: str | os.PathLike, payload: dict[str, Any], keep_previous: bool = True) -> Path:
    """Write `payload` atomically; with keep_previous, the file it replaces becomes
    `previous_path(path)` (renamed only once the new one is fully on disk)."""
    return atomic_write(path, lambda f: torch.save(payload, f),
                        previous=previous_path(path) if keep_previous else None)


def require_keys(state: Any, keys: Iterable[str], path: str | os.PathLike) -> None:
    """Raise CheckpointError naming `path` unless `state` is a dict holding every key."""
    if not isinstance(state, dict):
        raise CheckpointError(f"checkpoint {path} holds a {type(state).__name__}, not the "
                              "dict of state that checkpoint.save writes")
    missing = [k for k in keys if k not in state]
    if missing:
        raise CheckpointError(f"checkpoint {path} lacks {missing} (it has {sorted(state)}): "
                              "not a checkpoint of this kind, or from an older version")


def _damaged_member(path: Path) -> str | None:
    """The first member of a torch zip checkpoint whose bytes fail their CRC (torch.load reads
    tensor data unchecked: a flipped bit would load as a wrong weight); None where all pass or
    the file is no zip (torch.load then says why)."""
    try:
        with zipfile.ZipFile(path) as archive:
            if all(info.CRC == 0 for info in archive.infolist()):
                return None  # written with torch's CRCs turned off: nothing to check
            return archive.testzip()
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, RuntimeError, NotImplementedError,
            zlib.error):
        return None  # an odd or foreign zip: torch.load says what it makes of it


def load(path: str | os.PathLike, map_location: str | torch.device = "cpu",
         keys: Iterable[str] = ()) -> dict[str, Any]:
    """The payload `save` wrote to `path`, checked to hold `keys`; CheckpointError otherwise."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    damaged = _damaged_member(path)
    if damaged is not None:
        raise CheckpointError(f"checkpoint {path} is corrupt: its {damaged!r} fails its CRC check "
                              "(a bit flipped on disk or a torn copy; delete it, or resume from "
                              "another)")
    try:
        state = torch.load(path, map_location=map_location, weights_only=True)
    except _UNREADABLE as err:
        raise CheckpointError(
            f"checkpoint {path} is corrupt or not a checkpoint (delete it, or resume from "
            f"another): {type(err).__name__}: {err}"
        ) from err
    require_keys(state, keys, path)
    return state


@contextlib.contextmanager
def naming(path: str | os.PathLike, also: tuple[type[BaseException], ...] = ()):
    """Re-raise what a checkpoint's content breaks (a missing key, a wrong shape or state) as a
    CheckpointError naming the file: the payload unpickled, but is not what the caller saved."""
    try:
        yield
    except (CheckpointError, torch.OutOfMemoryError):
        raise  # already named; a device out of memory is no fault of the file
    except (KeyError, ValueError, TypeError, RuntimeError, IndexError, *also) as err:
        raise CheckpointError(
            f"checkpoint {path} does not fit this run: {type(err).__name__}: {err} (another "
            "kind of file, or written by another version of the config)"
        ) from err


def load_latest(path: str | os.PathLike, map_location: str | torch.device = "cpu",
                keys: Iterable[str] = ()) -> tuple[dict[str, Any], Path]:
    """Load `path`, or its previous version where `path` is missing or bad; return
    (payload, the file it came from).

    The fallback logs a warning naming both files. CheckpointError where neither
    holds a readable checkpoint with `keys`, with the reason for each.
    """
    path, previous = Path(path), previous_path(path)
    keys = tuple(keys)
    try:
        return load(path, map_location, keys), path
    except CheckpointError as err:
        if not previous.is_file():
            raise
        latest_error = err
    try:
        state = load(previous, map_location, keys)
    except CheckpointError as err:
        raise CheckpointError(f"no usable checkpoint: {latest_error}; and the previous one: "
                              f"{err}") from err
    # latest_error names `path` and says what is wrong with it.
    log.warning("%s; loading the previous checkpoint, %s, instead (the run repeats the steps "
                "since)", latest_error, previous)
    return state, previous


def _flatten(value: Any, prefix: str, out: dict[str, Any]) -> None:
    if isinstance(value, Mapping) and value:
        for key, item in value.items():
            _flatten(item, f"{prefix}.{key}" if prefix else str(key), out)
    else:
        out[prefix] = value


def _ignored(key: str, ignore: Sequence[str]) -> bool:
    return any(key == pattern or key.startswith(pattern + ".") for pattern in ignore)


_ABSENT = object()
MISSING = "???"  # OmegaConf's mark for a value filled in at run time
_short = reprlib.Repr()
_short.maxstring, _short.maxother, _short.maxlist, _short.maxdict = 80, 80, 8, 6


def config_mismatch(saved: Mapping[str, Any], current: Mapping[str, Any],
                    keys: Sequence[str] | None = ("algo", "obs", "env", "reward"),
                    ignore: Sequence[str] = RESUMABLE_KEYS,
                    defaults: Mapping[str, Any] | None = None) -> list[str]:
    """What differs between a checkpoint's resolved config and this run's, one line each.

    Compares the top-level sections `keys` (every section of either where None),
    flattened to dotted keys; lines read `algo._target_: 'a.TD3Agent' -> 'a.DDPGAgent'`
    (saved -> current; `(absent)` where one side lacks the key). Keys under `ignore`
    (dotted prefixes, RESUMABLE_KEYS by default) may change on resume and are skipped,
    as are values still `???` on either side (compare after filling them). Lists are
    compared whole. `defaults` (a config of the schema's defaults): a key the checkpoint
    lacks is no difference where this run keeps its default (a setting added since, left
    off, is what the old code did). An empty list means the weights fit this run.
    """
    flat_defaults: dict[str, Any] = {}
    if defaults is not None:
        _flatten(defaults, "", flat_defaults)
    sections = sorted(set(saved) | set(current)) if keys is None else list(keys)
    flat_saved: dict[str, Any] = {}
    flat_current: dict[str, Any] = {}
    for section in sections:
        if section in saved:
            _flatten(saved[section], section, flat_saved)
        if section in current:
            _flatten(current[section], section, flat_current)
    lines = []
    for key in sorted(set(flat_saved) | set(flat_current)):
        if _ignored(key, ignore):
            continue
        old, new = flat_saved.get(key, _ABSENT), flat_current.get(key, _ABSENT)
        if MISSING in (old, new):
            continue  # a `???` the workspace fills in at run time: nothing to compare yet
        if _same(old, new):
            continue
        if old is _ABSENT and key in flat_defaults and _same(flat_defaults[key], new):
            continue
        lines.append(f"{key}: {_show(old)} -> {_show(new)}")
    return lines


def _same(a: Any, b: Any) -> bool:
    return (a == b and type(a) is type(b)) or _numbers_equal(a, b)


def _numbers_equal(a: Any, b: Any) -> bool:
    # 1 and 1.0 are the same setting once YAML or a CLI override has typed it either way;
    # True and 1 are not.
    numbers = (int, float)
    return (isinstance(a, numbers) and isinstance(b, numbers) and not isinstance(a, bool)
            and not isinstance(b, bool) and a == b)


def _show(value: Any) -> str:
    return "(absent)" if value is _ABSENT else _short.repr(value)


def rng_state() -> dict[str, Any]:
    """The global generators of Python, NumPy and torch, in weights_only-safe form."""
    version, mt, gauss = random.getstate()
    name, keys, pos, has_gauss, cached = np.random.get_state()
    state: dict[str, Any] = {
        "python": {"version": version, "state": list(mt), "gauss": gauss},
        "numpy": {"name": name, "keys": torch.from_numpy(keys.astype(np.int64)), "pos": int(pos),
                  "has_gauss": int(has_gauss), "cached_gaussian": float(cached)},
        "torch": torch.get_rng_state(),
    }
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(state: dict[str, Any]) -> None:
    py = state["python"]
    random.setstate((py["version"], tuple(py["state"]), py["gauss"]))
    npy = state["numpy"]
    np.random.set_state((npy["name"], npy["keys"].numpy().astype(np.uint32), npy["pos"],
                         npy["has_gauss"], npy["cached_gaussian"]))
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])
