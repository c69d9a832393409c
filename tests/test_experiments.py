"""Experiment presets compose; tiny sweeps complete through joblib and submitit_local."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

ROOT = Path(__file__).resolve().parents[1]
CONF = str(ROOT / "conf")
PRESETS = ["paper_ddpg_baseline", "paper_ddpg_modified", "paper_ddpg_encoded", "paper_td3_modified",
           "paper_td3_tile_penalty"]
TINY = ["obs=pixels", "train.total_steps=24", "train.start_steps=16", "eval.every=24", "eval.episodes=1",
        "eval.video=false", "env.max_episode_steps=12", "algo.batch_size=4", "obs.height=60",
        "obs.width=80", "logger=none", "train.progress=false", "checkpoint.every=24"]


@pytest.mark.parametrize("name", PRESETS)
def test_preset_composes(name):
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("train", overrides=[f"+experiment={name}"])
    expect = {
        "paper_ddpg_baseline": ("ddpg.DDPGAgent", 10000, "velocity_steering", False),
        "paper_ddpg_modified": ("ddpg.DDPGAgent", 100000, "wheels", True),
        "paper_ddpg_encoded": ("ddpg.DDPGAgent", 100000, "wheels", True),
        "paper_td3_modified": ("td3.TD3Agent", 100000, "wheels", True),
        "paper_td3_tile_penalty": ("td3.TD3Agent", 100000, "wheels", True),
    }[name]
    assert cfg.algo._target_.endswith(expect[0])
    assert cfg.replay.capacity == expect[1]
    assert cfg.env.kwargs.action_mode == expect[2]
    assert cfg.algo.modified_critic == expect[3]
    if name == "paper_ddpg_baseline":
        assert cfg.algo.dropout == 0.5
    if name == "paper_ddpg_encoded":
        assert cfg.obs.kind == "encoded"
    if name == "paper_td3_tile_penalty":
        assert cfg.reward._target_.endswith("tile_penalty_reward") and cfg.reward.R == 500


def _sweep(tmp_path, launcher_args):
    env = {**os.environ, "WANDB_MODE": "disabled"}
    cmd = [sys.executable, str(ROOT / "scripts" / "train.py"), "--multirun",
           "reward.beta=5,20", *TINY, f"hydra.sweep.dir={tmp_path}", *launcher_args]
    r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=400)
    assert r.returncode == 0, r.stderr[-3000:]
    runs = sorted(p.parent for p in tmp_path.rglob("eval.jsonl"))
    assert len(runs) == 2, (list(tmp_path.rglob("*")), r.stderr[-2000:])
    for run in runs:
        assert (run / "checkpoints" / "latest.pt").exists()
    return runs


def test_tiny_sweep_through_joblib_then_video_and_report(tmp_path):
    runs = _sweep(tmp_path / "sweep", [])  # joblib is the default launcher
    overrides = " ".join((r / ".hydra" / "overrides.yaml").read_text() for r in runs)
    assert "reward.beta=5" in overrides and "reward.beta=20" in overrides
    # The sweep's results are where the comparison script finds them.
    out = tmp_path / "report"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "compare_runs.py"),
                    f"runs=[{tmp_path / 'sweep'}]", f"out={out}",
                    f"hydra.run.dir={tmp_path / 'compare_run'}"], check=True, cwd=tmp_path)
    text = (out / "report.md").read_text()
    assert "`reward.beta=5`" in text and "`reward.beta=20`" in text and "lane_distance_m" in text
    # A video of a trained checkpoint.
    vid = tmp_path / "video"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "render_video.py"),
                    f"checkpoint={runs[0] / 'checkpoints' / 'latest.pt'}", "episodes=1", f"out={vid}"],
                   check=True, cwd=ROOT, env={**os.environ, "WANDB_MODE": "disabled"})
    assert (vid / "episode_00.mp4").stat().st_size > 1000 and (vid / "metrics.json").exists()


def test_tiny_sweep_through_submitit_local(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    _sweep(tmp_path, ["hydra/launcher=submitit_local", "hydra.launcher.timeout_min=10"])


def test_tiny_sweep_through_ray_local(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")
    # Starts a local Ray (2 CPUs); on an existing cluster add
    # hydra.launcher.ray.init.address=auto, an absolute hydra.sweep.dir and
    # +hydra.launcher.ray.init.object_store_memory=null (README).
    _sweep(tmp_path, ["hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2",
                      "+hydra.launcher.ray.init.include_dashboard=false"])
