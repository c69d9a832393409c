"""A stop (SIGTERM, Ctrl-C, a submitit preemption) saves the run and a resume continues it
bit for bit as from any checkpoint."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

from driving import checkpoint
from driving.files import read_jsonl
from driving.training.workspace import TIMING_KEYS, Workspace

ROOT = Path(__file__).resolve().parents[1]
TOTAL = 400
# 50-step episodes: a train record every 50 steps. checkpoint.every beyond the run: whatever
# a stop keeps, only the stop saved.
TINY = ["env=pendulum", "obs=vector", "algo=td3", "logger=none", "train.progress=false",
        "env.max_episode_steps=50", "train.num_threads=1", "train.start_steps=60",
        "algo.batch_size=32", "algo.vector_hidden=[32,32]", "eval.every=150", "eval.episodes=1",
        "eval.final_episodes=0", "eval.video=false", "checkpoint.every=100000",
        "replay.save=true", "replay.capacity=5000"]
TIMING = set(TIMING_KEYS) | {"first_clean_lap_step", "best_step"}
"""Left out of the comparisons: the machine's timings, and the milestones, which the reference
run's extra end-of-run evaluations at the stop steps move (its first clean lap can come at one)."""


def _command(*overrides: str, multirun: bool = False) -> list[str]:
    return [sys.executable, str(ROOT / "scripts" / "train.py"), *(["-m"] if multirun else []),
            *TINY, *overrides]


def _env() -> dict[str, str]:
    return {**os.environ, "WANDB_MODE": "disabled", "OMP_NUM_THREADS": "1"}


def _last_step(path: Path) -> int:
    rows = read_jsonl(path)
    return rows[-1]["step"] if rows else 0


def _stop(run_dir: Path, signum: int, after_step: int, resume: bool) -> int:
    """Train in a subprocess, send `signum` once train.jsonl passed `after_step`; return the
    step the stop saved."""
    proc = subprocess.Popen(_command(f"train.total_steps={TOTAL}", f"train.resume={resume}",
                                     f"hydra.run.dir={run_dir}"),
                            cwd=run_dir.parent, env=_env(), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while _last_step(run_dir / "train.jsonl") < after_step:
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()[-3000:]
        time.sleep(0.02)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signum, err[-3000:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]
    assert f"{signal.Signals(signum).name}: stopping after this step" in (
        run_dir / "train.log").read_text()
    assert not (run_dir / "run.lock").exists()  # released on the way out
    state = checkpoint.load(run_dir / "checkpoints" / "latest.pt")
    replay = checkpoint.load(run_dir / "checkpoints" / "replay.pt")
    assert after_step < state["step"] < TOTAL and replay["step"] == state["step"]
    return int(state["step"])


def _records(path: Path, drop_steps: tuple[int, ...] = ()) -> list[dict]:
    return [{k: v for k, v in row.items() if k not in TIMING} for row in read_jsonl(path)
            if row["step"] not in drop_steps]


def _config(*overrides: str):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return compose("train", overrides=[*TINY, *overrides])


def test_sigterm_and_ctrl_c_save_and_a_resume_continues_bit_for_bit(tmp_path):
    run_dir = tmp_path / "stopped"
    first = _stop(run_dir, signal.SIGTERM, 100, resume=False)
    second = _stop(run_dir, signal.SIGINT, first + 100, resume=True)
    done = subprocess.run(_command(f"train.total_steps={TOTAL}", "train.resume=true",
                                   f"hydra.run.dir={run_dir}"),
                          cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]

    # The same run ended by train.total_steps at the two steps the signals stopped at, and
    # resumed each time (its end-of-run evaluations at those steps change nothing else).
    reference = tmp_path / "reference"
    for total, resume in ((first, "false"), (second, "true"), (TOTAL, "true")):
        Workspace(_config(f"train.total_steps={total}", f"train.resume={resume}"),
                  run_dir=reference).train()
    extra_evals = tuple(s for s in (first, second) if s % 150)
    assert _records(run_dir / "train.jsonl") == _records(reference / "train.jsonl")
    assert _records(run_dir / "eval.jsonl") == _records(reference / "eval.jsonl", extra_evals)
    stopped = checkpoint.load(run_dir / "checkpoints" / "latest.pt")
    ended = checkpoint.load(reference / "checkpoints" / "latest.pt")
    assert stopped["step"] == ended["step"] == TOTAL and stopped["agent"].keys() == ended["agent"].keys()
    for key, value in stopped["agent"].items():
        if isinstance(value, torch.Tensor):
            assert torch.equal(value, ended["agent"][key]), key
        elif isinstance(value, dict):  # optimiser states
            assert repr(value) == repr(ended["agent"][key]), key
        else:
            assert value == ended["agent"][key], key


def test_a_submitit_preemption_saves_requeues_and_resumes(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    sweep = tmp_path / "sweep"
    parent = subprocess.Popen(
        _command("hydra/launcher=submitit_local", "hydra.launcher.timeout_min=10",
                 f"hydra.sweep.dir={sweep}", f"train.total_steps={TOTAL}", multirun=True),
        cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    run_dir = sweep / "0"
    deadline = time.monotonic() + 180
    while _last_step(run_dir / "train.jsonl") < 100 or not (run_dir / "run.lock").exists():
        assert parent.poll() is None and time.monotonic() < deadline, parent.stdout.read()
        time.sleep(0.02)
    job_pid = json.loads((run_dir / "run.lock").read_text())["pid"]
    os.kill(job_pid, signal.SIGUSR2)  # what submitit's controller sends before a time limit
    out, _ = parent.communicate(timeout=300)
    assert parent.returncode == 0, out[-3000:]
    log = (run_dir / "train.log").read_text()
    assert "SIGUSR2: stopping after this step" in log and "was requeued: resuming" in log
    submitit_log = "".join(p.read_text() for p in sweep.glob(".submitit/*/*_log.*"))
    assert "Requeued job" in submitit_log
    steps = [r["step"] for r in read_jsonl(run_dir / "train.jsonl")]
    assert steps == sorted(set(steps))
    assert [r["step"] for r in read_jsonl(run_dir / "eval.jsonl")] == [150, 300, TOTAL]
    state = checkpoint.load(run_dir / "checkpoints" / "latest.pt")
    assert state["step"] == TOTAL and state["finished"]


def test_ctrl_c_to_the_whole_process_group_with_env_workers_still_saves(tmp_path):
    # A terminal's Ctrl-C (and SLURM's signal to a job) reaches the spawned env workers too:
    # they must leave the stop to the loop, which needs them to finish its step.
    run_dir = tmp_path / "run"
    proc = subprocess.Popen(_command(f"train.total_steps={TOTAL}", "train.num_envs=2",
                                     "train.overlap=true", f"hydra.run.dir={run_dir}"),
                            cwd=tmp_path, env=_env(), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 180
    while _last_step(run_dir / "train.jsonl") < 100:
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()[-3000:]
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGINT, err[-3000:]
    assert "Traceback" not in err, err[-3000:]
    state = checkpoint.load(run_dir / "checkpoints" / "latest.pt")
    assert 100 < state["step"] < TOTAL


def test_a_requeued_slurm_job_resumes_its_own_run_and_a_first_start_does_not(tmp_path,
                                                                            monkeypatch):
    for name in ("SUBMITIT_EXECUTOR", "SLURM_ARRAY_JOB_ID", "SLURM_ARRAY_TASK_ID"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("SLURM_JOB_ID", "4242")
    monkeypatch.setenv("SLURM_RESTART_COUNT", "0")
    run = ("train.total_steps=100", "train.start_steps=50", "eval.every=100")
    Workspace(_config(*run), run_dir=tmp_path).train()
    assert checkpoint.load(tmp_path / "checkpoints" / "latest.pt")["job_id"] == "4242"
    longer = ("train.total_steps=150", "train.start_steps=50", "eval.every=100")
    monkeypatch.setenv("SLURM_RESTART_COUNT", "1")  # SLURM requeued job 4242: same id
    ws = Workspace(_config(*longer), run_dir=tmp_path)
    assert ws.step == 100 and not (tmp_path / "previous").exists()
    ws.close()
    monkeypatch.setenv("SLURM_JOB_ID", "4243")  # another job's new run: the old one goes aside
    ws = Workspace(_config(*longer), run_dir=tmp_path)
    assert ws.step == 0 and len(list((tmp_path / "previous").iterdir())) == 1
    ws.close()
    monkeypatch.setenv("SLURM_JOB_ID", "4243")
    monkeypatch.setenv("SLURM_RESTART_COUNT", "0")  # a first start of the job that saved it
    Workspace(_config(*run), run_dir=tmp_path / "b").train()
    ws = Workspace(_config(*longer), run_dir=tmp_path / "b")
    assert ws.step == 0  # e.g. an interactive allocation starting a new run in the folder
    ws.close()
