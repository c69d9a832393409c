"""The one training loop reproduces, with train.num_envs=1, a lane run recorded before it existed."""

import json
import os
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

import driving.training.schema  # noqa: F401
from driving.training.workspace import Workspace

os.environ["WANDB_MODE"] = "disabled"
ROOT = Path(__file__).resolve().parents[1]
RECORDING = json.loads((ROOT / "tests" / "data" / "lane_run_10c6f28.json").read_text())


def read(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_one_env_lane_run_matches_the_run_recorded_before_the_redesign(tmp_path):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=RECORDING["overrides"])
    Workspace(cfg, run_dir=tmp_path).train()
    train = read(tmp_path / "train.jsonl")
    assert [r["step"] for r in train] == [r["step"] for r in RECORDING["train"]]
    for new, old in zip(train, RECORDING["train"], strict=True):
        assert new["episode_return"] == old["episode_reward"]
        assert new["episode_length"] == old["episode_length"]
        for key in ("critic_loss", "q", "actor_loss"):
            if key in old:
                assert new[key] == pytest.approx(old[key], rel=1e-6), key
    # The evaluation env is the process's second scene. At 10c6f28 a second scene rendered
    # 1-7 % of pixels 2-7 levels off the first (issue 12); now every scene renders the same
    # pose identically, so the evaluation's actions moved by float noise: approx, not ==.
    (evaluation,) = read(tmp_path / "eval.jsonl")
    (old_eval,) = RECORDING["eval"]
    assert evaluation["step"] == old_eval["step"]
    assert evaluation["episode_return"] == pytest.approx(old_eval["episode_reward"], rel=1e-4)
    assert evaluation["lane_distance_m"] == pytest.approx(old_eval["lane_distance_m/mean"], rel=1e-4)
