"""One writer per run folder: a second process is refused naming the holder, a lock left by
a killed process is taken over with a warning, and a refused run changes nothing."""

from __future__ import annotations

import errno
import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from driving import files
from driving.files import FolderLock, FolderLockedError

ROOT = Path(__file__).resolve().parents[1]
HOLD = ("import sys, time; from driving.files import FolderLock; "
        "lock = FolderLock(sys.argv[1], 'run.lock').acquire(); print('held', flush=True); "
        "time.sleep(120)")


def _holder(folder: Path) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE,
                            text=True, cwd=ROOT)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_second_process_is_refused_naming_the_holders_pid(tmp_path):
    proc = _holder(tmp_path)
    try:
        with pytest.raises(FolderLockedError, match=rf"being written by PID {proc.pid} on "):
            FolderLock(tmp_path, "run.lock").acquire()
    finally:
        proc.kill()
        proc.wait()


def test_a_stale_lock_of_a_killed_process_is_taken_over_with_a_warning(tmp_path, caplog):
    proc = _holder(tmp_path)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert json.loads((tmp_path / "run.lock").read_text())["pid"] == proc.pid  # left behind
    with caplog.at_level(logging.WARNING), FolderLock(tmp_path, "run.lock") as lock:
        assert lock.held
        assert json.loads(lock.path.read_text())["pid"] == os.getpid()
    assert f"stale lock {tmp_path / 'run.lock'} of PID {proc.pid}" in caplog.text
    assert not (tmp_path / "run.lock").exists()  # released: the file goes with it


def test_a_released_lock_is_taken_again_without_a_warning(tmp_path, caplog):
    with FolderLock(tmp_path):
        pass
    with caplog.at_level(logging.WARNING), FolderLock(tmp_path):
        pass
    assert "stale" not in caplog.text


def test_two_writers_in_one_process_exclude_each_other(tmp_path):
    with FolderLock(tmp_path):
        with pytest.raises(FolderLockedError, match=r"\(this process: another writer in it"):
            FolderLock(tmp_path).acquire()


def test_without_flock_a_live_holder_still_keeps_others_out(tmp_path, monkeypatch, caplog):
    import fcntl

    def no_flock(fd, operation):
        raise OSError(errno.ENOLCK, "No locks available")

    proc = _holder(tmp_path)
    try:
        monkeypatch.setattr(fcntl, "flock", no_flock)
        monkeypatch.setattr(files, "_flock_failed", False)
        with caplog.at_level(logging.WARNING):
            with pytest.raises(FolderLockedError, match=rf"PID {proc.pid}"):
                FolderLock(tmp_path, "run.lock").acquire()
        assert "cannot flock" in caplog.text
    finally:
        proc.kill()
        proc.wait()
    with FolderLock(tmp_path, "run.lock") as lock:  # its holder is dead now
        assert lock.held


# -- two training processes -----------------------------------------------------------------
TRAIN = ["env=pendulum", "obs=vector", "algo=td3", "logger=none", "train.progress=false",
         "train.num_threads=1", "train.start_steps=100", "algo.batch_size=32",
         "algo.vector_hidden=[32,32]", "eval.every=100000", "eval.episodes=1",
         "eval.final_episodes=0", "eval.video=false", "checkpoint.every=100",
         "replay.capacity=5000"]


def _train(run_dir: Path, *overrides: str) -> subprocess.Popen:
    cmd = [sys.executable, str(ROOT / "scripts" / "train.py"), *TRAIN, *overrides,
           f"hydra.run.dir={run_dir}"]
    env = {**os.environ, "WANDB_MODE": "disabled", "OMP_NUM_THREADS": "1"}
    return subprocess.Popen(cmd, cwd=run_dir.parent, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


def _wait_for(condition, proc: subprocess.Popen, seconds: float = 120) -> None:
    deadline = time.monotonic() + seconds
    while not condition():
        assert proc.poll() is None, proc.stderr.read()[-3000:]
        assert time.monotonic() < deadline
        time.sleep(0.05)


def test_a_second_training_run_into_a_busy_folder_is_refused_and_changes_nothing(tmp_path):
    run_dir = tmp_path / "run"
    first = _train(run_dir, "train.total_steps=1000000", "seed=3")
    try:
        _wait_for(lambda: (run_dir / "checkpoints" / "latest.pt").exists(), first)
        overrides = (run_dir / ".hydra" / "overrides.yaml").read_text()
        for resume in ("false", "true"):
            second = _train(run_dir, "train.total_steps=200", "seed=4", f"train.resume={resume}")
            _, err = second.communicate(timeout=120)
            assert second.returncode != 0
            assert f"being written by PID {first.pid}" in err, err[-3000:]
            # Hydra rewrote .hydra/ for the refused job; the holder's config is back.
            assert (run_dir / ".hydra" / "overrides.yaml").read_text() == overrides
            assert not (run_dir / "previous").exists()
        assert first.poll() is None  # the holder never noticed
    finally:
        first.kill()
        first.wait()
