"""A training run SIGKILLed at random points and resumed each time ends as one clean history."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TOTAL = 2400
ARGS = ["env=pendulum", "algo=td3", "logger=none", "train.progress=false", f"train.total_steps={TOTAL}",
        "train.start_steps=100", "algo.batch_size=32", "algo.vector_hidden=[32,32]", "eval.every=400",
        "eval.episodes=1", "eval.video=false", "checkpoint.every=100", "replay.save=true",
        "replay.capacity=5000"]


def _start(run_dir: Path, resume: bool) -> subprocess.Popen:
    cmd = [sys.executable, str(ROOT / "scripts" / "train.py"), *ARGS, f"hydra.run.dir={run_dir}",
           f"train.resume={'true' if resume else 'false'}"]
    env = {**os.environ, "WANDB_MODE": "disabled", "OMP_NUM_THREADS": "1"}
    return subprocess.Popen(cmd, cwd=run_dir.parent, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)


def _rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _steps_logged(run_dir: Path) -> int:
    path = run_dir / "train.jsonl"
    lines = path.read_text().splitlines() if path.exists() else []
    return json.loads(lines[-1])["step"] if lines and lines[-1].strip().endswith("}") else 0


def test_sigkill_at_random_points_then_resume_gives_one_clean_history(tmp_path):
    run_dir = tmp_path / "run"
    rng = np.random.default_rng(0)
    kills = 0
    for attempt in range(3):
        proc = _start(run_dir, resume=attempt > 0)
        # Kill at a random point once training has moved on from where it (re)started, so
        # every attempt dies mid-run on a fast machine as on a slow one.
        target = _steps_logged(run_dir) + int(rng.integers(150, 450))
        deadline = time.monotonic() + 120
        while proc.poll() is None and _steps_logged(run_dir) < target and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(float(rng.uniform(0.0, 0.3)))
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            proc.wait()
            kills += 1
    proc = _start(run_dir, resume=True)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err.decode()[-2000:]
    assert kills >= 2  # the run really was interrupted, more than once
    train = _rows(run_dir / "train.jsonl")
    steps = [r["step"] for r in train]
    assert steps == sorted(steps) and len(set(steps)) == len(steps)
    episodes = [r["episode"] for r in train]
    assert len(set(episodes)) == len(episodes)
    evals = [r["step"] for r in _rows(run_dir / "eval.jsonl")]
    assert evals == list(range(400, TOTAL + 1, 400))
    from driving import checkpoint

    state = checkpoint.load(run_dir / "checkpoints" / "latest.pt")
    assert state["step"] == TOTAL
