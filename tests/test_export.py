"""The ONNX actor export: the file alone, run by onnxruntime without duckdrive, acts as the policy."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

onnxruntime = pytest.importorskip("onnxruntime", reason="the export extra is not installed")
pytest.importorskip("onnxscript", reason="the export extra is not installed")

from driving.agents.td3 import TD3Agent  # noqa: E402
from driving.training.export import export_actor, export_agent  # noqa: E402
from driving.training.factory import load_policy  # noqa: E402
from driving.training.workspace import Workspace  # noqa: E402

os.environ["WANDB_MODE"] = "disabled"
ROOT = Path(__file__).resolve().parents[1]

# Run as `python -I -S`: no site-packages, no .pth files (so not duckdrive's editable-install
# finder), no PYTHONPATH, no current folder; only the folders given in argv[1] (those of
# numpy and onnxruntime) are put on sys.path.
RUNNER = """
import sys
sys.path[:0] = sys.argv[1].split("\\n")
import importlib.util
assert importlib.util.find_spec("driving") is None, "duckdrive is importable"
import numpy as np
import onnxruntime
actor = onnxruntime.InferenceSession(sys.argv[2], providers=["CPUExecutionProvider"])
obs = np.load(sys.argv[3])
np.save(sys.argv[4], actor.run(None, {"obs": obs})[0])
assert "torch" not in sys.modules
print(actor.get_inputs()[0].type, dict(actor.get_modelmeta().custom_metadata_map))
"""


def run_outside(model: Path, obs: np.ndarray, tmp_path: Path) -> tuple[np.ndarray, str]:
    """The exported file's actions for a batch of observations, computed in a python that
    can import numpy and onnxruntime and nothing of this project; and what it printed."""
    import onnxruntime

    folders = {str(Path(np.__file__).parents[1]), str(Path(onnxruntime.__file__).parents[1])}
    script, obs_path, out = tmp_path / "runner.py", tmp_path / "obs.npy", tmp_path / "actions.npy"
    script.write_text(RUNNER)
    np.save(obs_path, obs)
    done = subprocess.run([sys.executable, "-I", "-S", str(script), "\n".join(sorted(folders)),
                           str(model), str(obs_path), str(out)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return np.load(out), done.stdout


def pixel_agent(**kwargs) -> TD3Agent:
    """A pixel agent whose BatchNorm statistics are far from their initial values (so
    that train-mode BatchNorm in the file would show) and whose actions move with the frame."""
    torch.manual_seed(0)
    agent = TD3Agent((60, 80, 3), "pixels", [0.0, -1.0], [1.0, 1.0], **kwargs)
    with torch.no_grad():
        for module in agent.encoder.modules():
            if isinstance(module, torch.nn.BatchNorm2d):
                module.running_mean.uniform_(-0.5, 0.5)
                module.running_var.uniform_(0.5, 2.0)
        last = [m for m in agent.actor.modules() if isinstance(m, torch.nn.Linear)][-1]
        last.weight.mul_(3.0)
    return agent


@pytest.mark.parametrize("kwargs", [{}, {"shared_encoder": True, "layer_norm": True,
                                         "channels_last": True}],
                         ids=["separate", "shared_layer_norm_channels_last"])
def test_pixel_export_takes_env_frames_and_matches_the_agent_without_duckdrive(tmp_path, kwargs):
    agent = pixel_agent(**kwargs)
    path = export_agent(agent, tmp_path / "actor.onnx", pixels=True)
    # Five noisy frames from dark to bright: a random network's actions barely move with noise.
    noise = np.random.default_rng(0).integers(-40, 40, (5, 60, 80, 3))
    frames = np.clip(noise + np.linspace(20, 235, 5)[:, None, None, None], 0, 255).astype(np.uint8)
    expected = agent.act(frames, explore=False)
    assert np.ptp(expected, axis=0).min() > 100 * 1e-5  # the frames differ in their actions
    actions, printed = run_outside(path, frames, tmp_path)
    assert actions.dtype == np.float32 and actions.shape == (5, 2)
    np.testing.assert_allclose(actions, expected, atol=1e-5)
    input_type, metadata = printed.split(" ", 1)
    assert input_type == "tensor(uint8)"
    assert "'action_low': '[0.0, -1.0]'" in metadata
    # One frame, as the env gives it with a batch axis in front: the batch axis is free.
    one, _ = run_outside(path, frames[2:3], tmp_path)
    np.testing.assert_allclose(one[0], agent.act(frames[2], explore=False), atol=1e-5)


def test_export_leaves_the_agent_in_its_mode(tmp_path):
    agent = pixel_agent()
    agent.encoder.train()
    export_agent(agent, tmp_path / "actor.onnx", pixels=True)
    assert agent.encoder.training and agent.actor.training


def test_state_run_exports_to_a_small_file_that_drives_as_the_checkpoint(tmp_path):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=[
            "env=pendulum", "algo=td3", "train.num_threads=1", "train.progress=false",
            "logger=none", "train.total_steps=100", "train.start_steps=50", "algo.batch_size=16",
            "eval.every=100", "eval.episodes=1", "eval.final_episodes=0", "eval.video=false",
            "checkpoint.every=100"])
    run = tmp_path / "run"
    Workspace(cfg, run_dir=run).train()
    path = export_actor(run, tmp_path / "actor.onnx")
    policy = load_policy(run)
    env = policy.make_env()
    observations = []
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        observations.append(obs)
        observations.append(env.step(policy.act(obs))[0])
    env.close()
    obs = np.stack(observations)
    actions, printed = run_outside(path, obs, tmp_path)
    np.testing.assert_allclose(actions, policy.act(obs), atol=1e-5)
    assert np.abs(actions).max() <= 2.0  # Pendulum's torque bound, applied inside the file
    assert printed.startswith("tensor(float) ")
    session = onnxruntime.InferenceSession(str(path))
    metadata = {k: json.loads(v) for k, v in session.get_modelmeta().custom_metadata_map.items()}
    assert metadata["action_low"] == [-2.0] and metadata["step"] == policy.step
    assert path.stat().st_size < (run / "checkpoints" / "best.pt").stat().st_size / 3


def test_export_without_the_extra_names_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "onnxscript", None)  # what an absent package raises
    with pytest.raises(ModuleNotFoundError, match=r"pip install 'duckdrive\[export\]'"):
        export_agent(pixel_agent(), tmp_path / "actor.onnx", pixels=True)
    assert not (tmp_path / "actor.onnx").exists()
