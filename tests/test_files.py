"""driving.files: atomic writes and JSON-lines records that survive a crash, and what a
killed process leaves behind."""

from __future__ import annotations

import ast
import errno
import io
import logging
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

import driving.files
from driving import checkpoint
from driving.files import (
    NUMBER,
    JsonlError,
    WriteError,
    atomic_write,
    read_jsonl,
    remove_dead_process_folders,
    remove_orphan_temporaries,
    write_text,
)
from driving.training import logger


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = write_text(tmp_path / "result.json", "old")

    def dies_mid_write(f):
        f.write(b"half of the new")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(path, dies_mid_write)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["result.json"]


def test_write_makes_missing_folders_and_shareable_files(tmp_path):
    path = write_text(tmp_path / "a" / "b" / "report.md", "text")
    assert path.read_text() == "text"
    assert path.stat().st_mode & 0o777 == 0o644


def test_previous_keeps_the_replaced_version(tmp_path):
    path, previous = tmp_path / "latest.pt", tmp_path / "latest.prev.pt"
    atomic_write(path, lambda f: f.write(b"1"), previous=previous)
    assert not previous.exists()  # nothing to keep yet
    atomic_write(path, lambda f: f.write(b"2"), previous=previous)
    atomic_write(path, lambda f: f.write(b"3"), previous=previous)
    assert path.read_bytes() == b"3" and previous.read_bytes() == b"2"


def test_previous_is_untouched_when_the_new_write_fails(tmp_path):
    path, previous = tmp_path / "latest.pt", tmp_path / "latest.prev.pt"
    for content in (b"1", b"2"):
        atomic_write(path, lambda f, c=content: f.write(c), previous=previous)

    def fails(f):
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        atomic_write(path, fails, previous=previous)
    assert path.read_bytes() == b"2" and previous.read_bytes() == b"1"


def test_missing_records_file_reads_as_no_records(tmp_path):
    assert read_jsonl(tmp_path / "train.jsonl") == []


def test_records_skip_blank_lines(tmp_path):
    path = write_text(tmp_path / "eval.jsonl", '{"step": 1}\n\n{"step": 2}\n')
    assert read_jsonl(path) == [{"step": 1}, {"step": 2}]


def test_torn_last_line_is_left_out_with_a_warning_naming_the_file(tmp_path, caplog):
    path = write_text(tmp_path / "train.jsonl", '{"step": 1}\n{"step": 2}\n{"step": 3, "lo')
    with caplog.at_level(logging.WARNING):
        assert read_jsonl(path) == [{"step": 1}, {"step": 2}]
    assert str(path) in caplog.text and "line 3" in caplog.text and "torn" in caplog.text
    assert path.read_text().endswith('"lo')  # reading never edits the file


def test_torn_multibyte_character_on_the_last_line_counts_as_torn(tmp_path, caplog):
    path = tmp_path / "train.jsonl"
    path.write_bytes(b'{"step": 1}\n{"map": "caf' + "\u00e9".encode()[:1])
    with caplog.at_level(logging.WARNING):
        assert read_jsonl(path) == [{"step": 1}]
    assert str(path) in caplog.text


def test_bad_line_in_the_middle_fails_naming_file_and_line(tmp_path):
    path = write_text(tmp_path / "eval.jsonl", '{"step": 1}\n{"step": 2, "x\n{"step": 3}\n')
    with pytest.raises(JsonlError, match=r"eval\.jsonl, line 2"):
        read_jsonl(path)


def test_a_line_that_is_json_but_not_an_object_is_not_a_record(tmp_path):
    path = write_text(tmp_path / "eval.jsonl", '[1, 2]\n{"step": 3}\n')
    with pytest.raises(JsonlError, match="line 1"):
        read_jsonl(path)


def test_the_old_modules_hand_out_the_same_functions_not_copies():
    assert checkpoint.atomic_write is atomic_write
    assert checkpoint.write_text is write_text
    assert logger.read_jsonl is read_jsonl


def test_files_is_the_bottom_layer_and_imports_only_the_standard_library():
    tree = ast.parse(Path(driving.files.__file__).read_text())
    imported = {alias.name.split(".")[0] for node in ast.walk(tree)
                if isinstance(node, ast.Import) for alias in node.names}
    imported |= {node.module.split(".")[0] for node in ast.walk(tree)
                 if isinstance(node, ast.ImportFrom) and node.module}
    assert imported <= set(sys.stdlib_module_names) | {"__future__"}, imported


class FullDisk(io.RawIOBase):
    """A file on a disk that fills up after `room` bytes."""

    def __init__(self, f, room: int):
        self.f, self.room = f, room

    def writable(self) -> bool:
        return True

    def write(self, data) -> int:
        if len(data) > self.room:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.room -= len(data)
        return self.f.write(data)


def test_a_full_disk_under_torch_save_names_the_file_and_the_free_space(tmp_path):
    # torch's own error is "[enforce fail at inline_container.cc] unexpected pos": no file.
    path = tmp_path / "checkpoints" / "latest.pt"
    with pytest.raises(WriteError, match=r"cannot write .*latest\.pt: No space left on device "
                                         r"\([0-9.]+ [kMGT]?B(ytes)? free on its file system\)") as err:
        atomic_write(path, lambda f: torch.save({"w": torch.zeros(10_000)}, FullDisk(f, 1000)))
    assert err.value.errno == errno.ENOSPC
    assert not path.exists() and list(path.parent.iterdir()) == []


def test_a_write_error_that_is_no_disk_error_passes_unchanged(tmp_path):
    def buggy(f):
        raise TypeError("not a tensor")

    with pytest.raises(TypeError, match="not a tensor"):
        atomic_write(tmp_path / "x.pt", buggy)


def test_a_record_field_of_the_wrong_type_names_file_and_line(tmp_path):
    path = tmp_path / "train.jsonl"
    path.write_text('{"step": 1}\n{"step": "abc"}\n{"step": 3}\n')
    with pytest.raises(JsonlError, match=r"train\.jsonl, line 2: 'step' is 'abc'"):
        read_jsonl(path, fields={"step": NUMBER})
    path.write_text('{"step": 1}\n{"step": true}\n')  # the last line parsed: it is not torn
    with pytest.raises(JsonlError, match="line 2: 'step' is True"):
        read_jsonl(path, fields={"step": NUMBER})
    assert len(read_jsonl(path)) == 2


def test_orphan_temporaries_of_atomic_write_are_removed_and_nothing_else(tmp_path, caplog):
    orphan = tmp_path / ".latest.pt.k2x_9a0b.tmp"  # mkstemp's name for latest.pt's temporary
    orphan.write_bytes(b"x" * 2_000_000)
    keep = ["latest.pt", "notes.tmp", ".hidden", "replay.pt.tmp"]
    for name in keep:
        (tmp_path / name).write_text("keep")
    with caplog.at_level(logging.WARNING):
        assert remove_orphan_temporaries(tmp_path) == [orphan]
    assert "2.0 MB" in caplog.text and "latest.pt" in caplog.text
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(keep)
    assert remove_orphan_temporaries(tmp_path / "missing") == []


def test_folders_of_dead_processes_are_removed_those_of_live_ones_kept(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    dead_pid = int(dead.stdout)
    for name in (f"duckdrive_scene_{dead_pid}_ab12", f"duckdrive_scene_{os.getpid()}_cd34",
                 "duckdrive_scene_ef56", "other_1_x"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "ground.png").write_bytes(b"png")
    (tmp_path / f"duckdrive_scene_{dead_pid}_file").write_text("a file, not a folder")
    removed = remove_dead_process_folders("duckdrive_scene_", tmp_path)
    assert [p.name for p in removed] == [f"duckdrive_scene_{dead_pid}_ab12"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([
        f"duckdrive_scene_{os.getpid()}_cd34", "duckdrive_scene_ef56", "other_1_x",
        f"duckdrive_scene_{dead_pid}_file"])


def test_progress_off_a_terminal_is_plain_periodic_lines(monkeypatch, caplog):
    """A bar written into a log file would be carriage-return lines: off a terminal, progress
    is one plain line per interval and one at the end."""
    import logging

    from driving import progress

    monkeypatch.setattr(progress, "on_terminal", lambda: False)
    clock = iter(range(0, 10_000, 7))
    monkeypatch.setattr(progress.time, "monotonic", lambda: float(next(clock)))
    with caplog.at_level(logging.INFO, logger="progress"):
        with progress.bar(total=100, desc="collect", unit="frame", every_s=20) as bar:
            for _ in range(100):
                bar.update(1)
    lines = [r.getMessage() for r in caplog.records]
    assert lines and all("\r" not in line for line in lines)
    assert lines[-1].startswith("collect: 100/100 frame (100 %)") and lines[-1].endswith("(done)")
    assert 10 <= len(lines) <= 60  # about every 20 s of a 700-1400 s loop, not every update
    assert progress.bar(total=5, disable=True).line().startswith("progress: 0/5")


def test_a_killed_process_scene_folder_is_removed_by_the_next_one(tmp_path):
    """The sim's temp folder carries its PID, so a later process removes what a SIGKILLed one
    left (it used to stay forever: the name said nothing of its owner)."""
    import signal
    import subprocess
    import sys
    import tempfile

    code = ("import sys, time\nfrom driving.sim.client import SharedClient\n"
            "print(SharedClient.files_dir(), flush=True)\ntime.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    folder = Path(proc.stdout.readline().strip())
    assert folder.is_dir() and f"_{proc.pid}_" in folder.name
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert folder.is_dir()  # no cleanup ran
    out = subprocess.run([sys.executable, "-c", "from driving.sim.client import SharedClient\n"
                          "print(SharedClient.files_dir())"], capture_output=True, text=True,
                         timeout=60, check=True)
    assert not folder.exists() and Path(out.stdout.strip().splitlines()[-1]).parent == Path(
        tempfile.gettempdir())
