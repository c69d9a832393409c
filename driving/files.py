"""Files that survive crashes: atomic writes, JSON-lines records, one writer per folder
(stdlib only).

The bottom layer: every module that writes a result, a manifest or a checkpoint
goes through `atomic_write`, so a crash or a full disk leaves either the old
file or the new one, never half of one, and a failed write names its file and
the space left. `read_jsonl` reads the append-only record files (train.jsonl,
eval.jsonl) that a crash can leave with one torn last line. `FolderLock` keeps
a second process out of a folder that one is writing; `remove_orphan_temporaries`
and `remove_dead_process_folders` clear what a killed process left behind.
"""

from __future__ import annotations

import errno
import glob
import json
import logging
import os
import re
import shutil
import socket
import tempfile
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, Any

log = logging.getLogger(__name__)
_dir_fsync_failed = False
_flock_failed = False


class JsonlError(ValueError):
    """A JSON-lines file with a line that is not a JSON object (before its last line), or a
    record whose field has the wrong type."""


class WriteError(OSError):
    """A write that failed (a full disk, a quota): names the file and the space left."""


class FolderLockedError(RuntimeError):
    """Another live process holds the folder's lock."""


def _free_space(folder: Path) -> str:
    try:
        free = shutil.disk_usage(folder).free
    except OSError as err:
        return f"free space unknown ({err.strerror})"
    for unit in ("bytes", "kB", "MB", "GB", "TB"):
        if free < 1000 or unit == "TB":
            return f"{free:.0f} {unit} free" if unit == "bytes" else f"{free:.1f} {unit} free"
        free /= 1000
    raise AssertionError("unreachable")


def _os_error(err: BaseException) -> OSError | None:
    """The OSError behind `err`: itself, or the one torch's writer hides in its context (its
    RuntimeError says only 'unexpected pos' in inline_container.cc)."""
    seen = 0
    while err is not None and seen < 8:
        if isinstance(err, OSError):
            return err
        err = err.__cause__ or err.__context__
        seen += 1
    return None


def write_failure(path: str | os.PathLike, err: BaseException) -> WriteError | None:
    """A WriteError naming `path` and the free space of its file system, where `err` is (or
    hides) an OSError; None otherwise (a bug in the writer, not the disk)."""
    cause = _os_error(err)
    if cause is None or isinstance(err, WriteError):
        return None
    path = Path(path)
    why = cause.strerror or str(cause)
    return WriteError(cause.errno, f"cannot write {path}: {why} ({_free_space(path.parent)} "
                                   "on its file system)")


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
    except BaseException as err:
        if os.path.exists(tmp):
            os.unlink(tmp)  # before measuring: the space left is what a retry would have
        failure = write_failure(path, err)
        if failure is not None:
            raise failure from err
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


NUMBER = (int, float)
"""For read_jsonl's `fields`: a JSON number (true and false are not numbers here)."""


def _check_fields(record: dict[str, Any], fields: Mapping[str, tuple[type, ...]], path: Path,
                  n: int) -> None:
    for key, kinds in fields.items():
        value = record.get(key)
        if key in record and (isinstance(value, bool) or not isinstance(value, kinds)):
            names = " or ".join(k.__name__ for k in kinds)
            raise JsonlError(f"{path}, line {n}: {key!r} is {value!r} (a JSON "
                             f"{type(value).__name__}), not a {names}: fix or remove the line "
                             "by hand")


def read_jsonl(path: str | os.PathLike,
               fields: Mapping[str, tuple[type, ...]] | None = None) -> list[dict[str, Any]]:
    """The records of a JSON-lines file, one JSON object a line; [] if there is no file.

    A torn last line (a crash or a full disk mid-write) is left out with a warning
    naming the file; a bad line anywhere before it raises JsonlError naming the
    file and the line, since that is not what a crash leaves and guessing would
    hide real damage. `fields` (key -> accepted types, e.g. {"step": NUMBER}):
    a record holding a key of another type is a JsonlError naming file and line,
    wherever it is (a line that parses was not torn). Blank lines are skipped. The
    file itself is not changed.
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
            if fields:
                _check_fields(records[-1], fields, path, n)
        except JsonlError:
            raise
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


def _pid_runs(pid: int) -> bool:
    """Whether process `pid` exists on this machine (it may belong to another user)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class FolderLock:
    """One writer per folder: an exclusive lock on `folder/name`, a file that names its holder.

    The kernel holds the lock (`flock`), so it ends with its process however that ends;
    a SIGKILL leaves only the file, whose next taker warns that it takes over the stale
    lock of that PID. `acquire` raises FolderLockedError naming the holder's PID, host
    and start while another process (or another FolderLock in this one) holds it.
    Where the file system has no flock (ENOLCK, EOPNOTSUPP: some network mounts) the
    holder's PID decides, with a warning once: a live PID on this host, or any PID on
    another, still holds it.
    """

    def __init__(self, folder: str | os.PathLike, name: str = "writer.lock"):
        self.folder = Path(folder)
        self.path = self.folder / name
        self._fd: int | None = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def acquire(self) -> FolderLock:
        self.folder.mkdir(parents=True, exist_ok=True)
        for _ in range(100):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                locked = self._flock(fd)
                # A holder unlinks the file as it releases: a lock on that unlinked file
                # keeps no one out, so try again on the file now at the path.
                try:
                    same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
                except FileNotFoundError:
                    same = False
                if not same:
                    os.close(fd)
                    continue
                holder = self._holder(fd)
                if not locked and holder and self._holds(holder):
                    raise FolderLockedError(self._refusal(holder))
                if holder:
                    log.warning("taking over the stale lock %s of PID %s on %s (since %s): that "
                                "process no longer holds it (killed before it could release it)",
                                self.path, holder.get("pid"), holder.get("host"),
                                holder.get("since"))
                me = {"pid": os.getpid(), "host": socket.gethostname(),
                      "since": time.strftime("%Y-%m-%d %H:%M:%S")}
                os.ftruncate(fd, 0)
                os.pwrite(fd, json.dumps(me).encode(), 0)
                os.fsync(fd)
            except BaseException:
                os.close(fd)
                raise
            self._fd = fd
            return self
        raise FolderLockedError(f"{self.path}: could not take the lock in 100 tries (other "
                                "processes keep taking and releasing it)")

    def _flock(self, fd: int) -> bool:
        """True once this process holds the kernel lock; False where the file system has none."""
        import fcntl

        global _flock_failed
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            raise FolderLockedError(self._refusal(self._holder(fd))) from None
        except OSError as err:
            if err.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                raise
            if not _flock_failed:
                _flock_failed = True
                log.warning("cannot flock %s (%s): judging its lock by the holder's PID alone, "
                            "which two processes starting in the same instant can both pass",
                            self.path, err.strerror)
            return False

    @staticmethod
    def _holder(fd: int) -> dict[str, Any]:
        try:
            holder = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
        except (ValueError, OSError):
            return {}
        return holder if isinstance(holder, dict) else {}

    @staticmethod
    def _holds(holder: dict[str, Any]) -> bool:
        pid = holder.get("pid")
        if holder.get("host") != socket.gethostname():
            return True  # no way to look at another machine's processes
        return isinstance(pid, int) and pid != os.getpid() and _pid_runs(pid)

    def _refusal(self, holder: dict[str, Any]) -> str:
        pid = holder.get("pid", "unknown (it is just starting)")
        who = " (this process: another writer in it is still open)" if pid == os.getpid() else ""
        return (f"{self.folder} is being written by PID {pid}{who} on "
                f"{holder.get('host', 'an unknown host')} since {holder.get('since', '?')} "
                f"(lock {self.path}): one writer per folder. Wait for it to end, stop it, or "
                "choose another folder")

    def release(self) -> None:
        """Remove the file and let go (idempotent); the kernel lets go anyway at exit."""
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            os.unlink(self.path)  # while still holding it: see acquire
        except FileNotFoundError:
            pass
        finally:
            os.close(fd)

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()

    def __del__(self) -> None:
        if self._fd is not None:
            self.release()


# atomic_write's temporaries: "." + the file's name + "." + mkstemp's 8 characters + ".tmp"
_TEMPORARY = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp$")


def remove_orphan_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Delete what `atomic_write` left in `folder` when its process was killed mid-write (a
    complete checkpoint that never got its rename, or half of a replay buffer: gigabytes).
    Only for a folder no live process writes: hold its FolderLock. Returns what went."""
    folder = Path(folder)
    removed = []
    if not folder.is_dir():
        return removed
    for path in sorted(folder.iterdir()):
        if path.is_file() and _TEMPORARY.match(path.name):
            size = path.stat().st_size
            path.unlink()
            removed.append(path)
            log.warning("removed %s (%.1f MB), left by a process killed while writing %s",
                        path, size / 1e6, path.name[1:].rsplit(".", 2)[0])
    return removed


def remove_dead_process_folders(prefix: str, parent: str | os.PathLike | None = None,
                                ) -> list[Path]:
    """Delete the folders `parent/<prefix><pid>_*` (parent: the temp dir) whose process `pid`
    no longer runs on this machine: what a process killed before its cleanup left. A folder
    whose name carries no PID after `prefix` is left alone: nothing says whether its process
    still needs it. Returns what went."""
    parent = Path(parent or tempfile.gettempdir())
    owner = re.compile(re.escape(prefix) + r"(\d+)_")
    removed = []
    for path in sorted(parent.glob(glob.escape(prefix) + "*")):
        match = owner.match(path.name)
        if not match or not path.is_dir() or path.is_symlink() or _pid_runs(int(match[1])):
            continue
        shutil.rmtree(path, ignore_errors=True)
        if not path.exists():
            removed.append(path)
    if removed:
        log.warning("removed %d folder(s) %s* of processes that no longer run (killed before "
                    "their cleanup): %s", len(removed), parent / prefix,
                    ", ".join(p.name for p in removed))
    return removed


def loadavg() -> str:
    """/proc/loadavg as the kernel writes it ("n/a" where there is none): every figure of time
    carries it, since this machine is shared and noisy."""
    try:
        with open("/proc/loadavg") as f:
            return f.read().strip()
    except OSError:
        return "n/a"
