"""A shared run folder is data: loading one never imports or runs anything it names.

Each payload below ran code through `load_policy` (Hydra's instantiate on the checkpoint's
own config) or through gymnasium's `module:Name` env ids before loading was checked."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

import driving.training.schema  # noqa: F401
from driving import checkpoint as ckpt
from driving.checkpoint import CheckpointError
from driving.training.saved import SavedConfigError, check_config
from driving.training.workspace import Workspace

os.environ["WANDB_MODE"] = "disabled"
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A real, tiny trained run (Pendulum, vector TD3)."""
    out = tmp_path_factory.mktemp("run")
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=[
            "env=pendulum", "train.num_threads=1", "train.progress=false", "logger=none",
            "train.total_steps=40", "train.start_steps=20", "eval.every=40", "eval.episodes=1",
            "eval.final_episodes=0", "checkpoint.every=40", "env.max_episode_steps=20"])
    Workspace(cfg, run_dir=out).train()
    return out


def _plant(run_dir: Path, tmp_path: Path, edit) -> tuple[Path, Path]:
    """A copy of the run whose checkpoints carry `edit(config, marker)`; (folder, marker)."""
    import shutil

    planted = tmp_path / "shared_run"
    shutil.copytree(run_dir, planted)
    marker = tmp_path / "PWNED"
    for name in ("best.pt", "latest.pt"):
        path = planted / "checkpoints" / name
        if path.is_file():
            state = ckpt.load(path)
            edit(state["config"], str(marker))
            ckpt.save(path, state, keep_previous=False)
    return planted, marker


def _nested_open(config, marker):
    config["algo"]["vector_hidden"] = {"_target_": "builtins.open", "file": marker, "mode": "w"}


def _top_target(config, marker):
    config["algo"]["_target_"] = "os.system"


def _nested_torch_load(config, marker):
    config["algo"]["dropout"] = {"_target_": "torch.load", "f": marker, "weights_only": False}


def _module_env_id(config, marker):
    config["env"]["id"] = "duckdrive_payload:Evil-v0"


def _reward_module(config, marker):
    # "rewards_payload" passed the old check, which only asked that the module name start with
    # "rewards"
    config["env"]["id"] = "duckdrive/LaneFollowing-v0"
    config["reward"] = {"_target_": "rewards_payload.build"}


PAYLOADS = {"nested builtins.open": _nested_open, "top-level os.system": _top_target,
            "nested torch.load": _nested_torch_load, "module:Name env id": _module_env_id,
            "reward from another package": _reward_module}


@pytest.fixture
def payload_modules(tmp_path, monkeypatch):
    """Importable modules that write the marker when imported (what a `module:` id or a
    reward `_target_` would import)."""
    pkg = tmp_path / "mods"
    pkg.mkdir()
    code = f"open({str(tmp_path / 'PWNED')!r}, 'w').write('imported')\n"
    (pkg / "duckdrive_payload.py").write_text(code)
    (pkg / "rewards_payload.py").write_text(code + "def build(**kw):\n    raise SystemExit(9)\n")
    monkeypatch.syspath_prepend(str(pkg))
    return pkg


@pytest.mark.parametrize("name", PAYLOADS)
def test_no_payload_runs_through_any_loader(run_dir, tmp_path, payload_modules, name):
    from driving.analysis.report import write_report
    from driving.training.factory import load_policy, make_env_from_run

    planted, marker = _plant(run_dir, tmp_path, PAYLOADS[name])
    for load in (load_policy, make_env_from_run,
                 lambda p: write_report([p], tmp_path / "cmp", reference="controller")):
        with pytest.raises(SavedConfigError, match=r"shared_run.*refused"):
            load(planted)
        assert not marker.exists(), f"{name}: {load} ran the payload"


@pytest.mark.parametrize("script,arg,name", [
    ("evaluate.py", "run", "nested builtins.open"),
    ("render_video.py", "checkpoint", "nested torch.load"),
    ("evaluate.py", "run", "module:Name env id"),
])
def test_commands_refuse_a_planted_run_naming_file_and_key(run_dir, tmp_path, payload_modules,
                                                           script, arg, name):
    planted, marker = _plant(run_dir, tmp_path, PAYLOADS[name])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(payload_modules), str(ROOT)]),
           "WANDB_MODE": "disabled"}
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / script), f"{arg}={planted}",
                           "episodes=1", f"out={tmp_path / 'out'}"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert "refused" in proc.stderr and "shared_run" in proc.stderr, proc.stderr[-2000:]
    key = "env.id" if "env id" in name else "algo."
    assert key in proc.stderr
    assert not marker.exists()


def test_the_real_run_still_loads_and_acts(run_dir):
    import numpy as np

    from driving.training.factory import load_policy

    policy = load_policy(run_dir)
    action = policy.act(np.zeros(3, np.float32))
    assert action.shape == (1,) and np.all(np.isfinite(action))


def test_nan_weights_are_refused_when_loaded(run_dir, tmp_path):
    import shutil

    import torch

    from driving.training.factory import load_policy

    copy = tmp_path / "nan_run"
    shutil.copytree(run_dir, copy)
    for name in ("best.pt", "latest.pt"):
        path = copy / "checkpoints" / name
        if path.is_file():
            state = ckpt.load(path)
            first = next(k for k, v in state["agent"]["actor"].items()
                         if torch.is_tensor(v) and v.is_floating_point())
            state["agent"]["actor"][first] = torch.full_like(state["agent"]["actor"][first],
                                                             float("nan"))
            ckpt.save(path, state, keep_previous=False)
    with pytest.raises(CheckpointError, match=r"nan_run.*NaN"):
        load_policy(copy)


@pytest.mark.parametrize("config,key", [
    ({"algo": {"_target_": "driving.agents.td3.TD3Agent", "x": {"_partial_": True}}}, "algo.x._partial_"),
    ({"train": {"warmup": {"expert": {"_target_": "subprocess.Popen"}}}}, "train.warmup.expert._target_"),
    ({"env": {"id": "Pendulum-v1", "kwargs": {"f": {"_target_": "os.remove"}}}}, "env.kwargs.f._target_"),
    ({"reward": "no_such_reward", "env": {"id": "duckdrive/LaneFollowing-v0"}}, "reward"),
    ({"env": {"id": "NotRegistered-v9"}}, "env.id"),
    ({"algo": {"obs_shape": object()}}, "algo.obs_shape"),
])
def test_check_config_names_the_key_it_refuses(config, key):
    with pytest.raises(SavedConfigError, match=rf"ckpt\.pt: config key '{key}'"):
        check_config(config, "ckpt.pt")


def test_registered_names_pass():
    config = {"algo": {"_target_": "driving.agents.ddpg.DDPGAgent"},
              "reward": {"_target_": "rewards.progress.driving_reward", "beta": 3.0},
              "env": {"id": "duckdrive/LaneFollowing-v0"},
              "train": {"warmup": {"expert": {"_target_": "driving.experts.LaneFollowingController"}}}}
    assert check_config(config, "ckpt.pt") == config


def test_a_lane_run_saved_before_render_ground_is_evaluated_on_the_ground_it_saw():
    from driving.training.factory import run_env

    config = {"env": {"id": "duckdrive/LaneFollowing-v0", "kwargs": {"map": "loop", "render": {}}},
              "obs": {"kind": "state"}}
    env = run_env(config, Path("."))
    try:
        assert env.unwrapped.render_params.ground == "baked"
    finally:
        env.close()
    config["env"]["kwargs"]["render"] = {"ground": "tiles"}
    env = run_env(config, Path("."))
    try:
        assert env.unwrapped.render_params.ground == "tiles"
    finally:
        env.close()
