"""Files that survive crashes: atomic writes and JSON-lines records (stdlib only).

The bottom layer: every module that writes a result, a manifest or a checkpoint
goes through `atomic_write`, so a crash or a full disk leaves either the old
file or the new one, never half of one. `read_jsonl` reads the append-only
record files (train.jsonl, eval.jsonl) that a crash can leave with one torn
last line.
"""

from __future__ import annotations

import json
import logging
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

log = logging.getLogger(__name__)
_dir_fsync_failed = False


class JsonlError(ValueError):
    """A JSON-lines file with a line that is not a JSON object, before its last line."""


def _fsync_dir(folder: Path) -> None:
    # The rename is atomic but lives in the directory entry: without this a power
    # loss right after os.replace can still bring back the old file (or none).
    global _dir_fsync_failed
    if os.name != "posix" or _dir_fsync_failed:
        return  # Windows cannot open a directory; NTFS journals the rename itself
    try:
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as err:  # some network and FUSE file systems refuse it (EINVAL)
        _dir_fsync_failed = True
        log.warning("cannot fsync directory %s (%s): renames are atomic but may not survive "
                    "a power loss; not trying again in this process", folder, err)


def atomic_write(path: str | os.PathLike, write: Callable[[IO[bytes]], None], *,
                 previous: str | os.PathLike | None = None) -> Path:
    """Call write(f) on a temporary file beside `path`, fsync, then rename it over `path`.

    A crash or a full disk leaves the previous file intact, never a half-written one.
    With `previous`, an existing `path` is first renamed to `previous` (replacing
    what was there), so the last two versions are kept. That happens only after
    the new content is safely on disk; a crash between the two renames leaves
    `previous` (the newest complete version) and no `path`, which readers that
    know about `previous` fall back to.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are meant to be shared
        if previous is not None and path.exists():
            os.replace(path, previous)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _fsync_dir(path.parent)
    return path


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Atomically write a text file (result files, reports, manifests)."""
    return atomic_write(path, lambda f: f.write(text.encode()))


def _parse_line(raw: bytes) -> dict[str, Any]:
    record = json.loads(raw.decode("utf-8"))
    if not isinstance(record, dict):
        raise ValueError(f"a JSON {type(record).__name__}, not an object")
    return record


def read_jsonl(path: str | os.PathLike) -> list[dict[str, Any]]:
    """The records of a JSON-lines file, one JSON object a line; [] if there is no file.

    A torn last line (a crash or a full disk mid-write) is left out with a warning
    naming the file; a bad line anywhere before it raises JsonlError naming the
    file and the line, since that is not what a crash leaves and guessing would
    hide real damage. Blank lines are skipped. The file itself is not changed.
    """
    path = Path(path)
    if not path.exists():
        return []
    lines = path.read_bytes().split(b"\n")
    numbered = [(n, raw) for n, raw in enumerate(lines, start=1) if raw.strip()]
    records = []
    for i, (n, raw) in enumerate(numbered):
        try:
            records.append(_parse_line(raw))
        except ValueError as err:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
            # JSONDecodeError's own text says "line 1", counting within this one line.
            why = f"{err.msg}, column {err.colno}" if isinstance(err, json.JSONDecodeError) \
                else str(err)
            if i < len(numbered) - 1:
                raise JsonlError(f"{path}, line {n}: not a JSON record ({why}), and it is not "
                                 "the last line, so it is not a torn write: fix or remove "
                                 "the line by hand") from err
            log.warning("%s: line %d is torn (%s), likely a crash mid-write: left out",
                        path, n, why)
    return records


def available_memory() -> int:
    """Bytes the kernel says a new allocation can use (MemAvailable; free pages elsewhere)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")


def file_sha256(path: str | os.PathLike) -> str:
    """The hex sha256 of a file's bytes (read in 1 MiB blocks)."""
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
