"""The one training loop reproduces, with train.num_envs=1, a lane run recorded before it existed."""

import json
import os
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

import driving.training.schema  # noqa: F401
from driving.training.workspace import Workspace

os.environ["WANDB_MODE"] = "disabled"
ROOT = Path(__file__).resolve().parents[1]
RECORDING = json.loads((ROOT / "tests" / "data" / "lane_run_10c6f28.json").read_text())
# The recording was made on an Intel CPU with AVX-512 and AMX. Another CPU (AVX2: an AMD EPYC
# here) sums the networks' dot products in another order; the float noise that leaves, amplified
# by Adam's first steps (g / sqrt(v) of tiny gradients), moved the learned numbers of this 98-step
# run by up to 18 % there (actor_loss 4.00 against 3.40), while every step before the first update
# matched to the bit. AVX-512 alone does not make it the same CPU: on an AMD EPYC with AVX-512
# and AVX512-BF16 but no AMX the learned numbers moved by up to 8 % (actor_loss; the evaluation's
# return 2.9 %). So: everything exact on the recording's kind of CPU (AVX-512 with AMX);
# elsewhere the steps, episode lengths and the pre-update episodes exact, the learned numbers
# within 25 %.
SAME_CPU = (torch.backends.cpu.get_cpu_capability() == "AVX512"
            and bool(getattr(torch.cpu, "_is_amx_tile_supported", lambda: False)()))
LEARNED_REL = 1e-6 if SAME_CPU else 0.25


def read(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


RECORDED_DEFAULTS = ["obs=pixels", "reward=lane", "env.kwargs.wheel_low=0.0",
                     "env.kwargs.wheel_high=1.0", "eval.final_episodes=0", "eval.seed=null",
                     "eval.max_episode_steps=null", "replay.save=false",
                     "env.kwargs.render.ground=baked"]
"""The defaults the recording ran with, which its overrides did not need to name (the defaults
are the state recipe's now)."""


def test_one_env_lane_run_matches_the_run_recorded_before_the_redesign(tmp_path):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=[*RECORDED_DEFAULTS, *RECORDING["overrides"]])
    Workspace(cfg, run_dir=tmp_path).train()
    train = read(tmp_path / "train.jsonl")
    assert [r["step"] for r in train] == [r["step"] for r in RECORDING["train"]]
    for new, old in zip(train, RECORDING["train"], strict=True):
        assert new["episode_length"] == old["episode_length"]
        learned = "critic_loss" in old  # an episode during which the agent updated
        if not learned:
            assert new["episode_return"] == old["episode_reward"]
            continue
        assert new["episode_return"] == pytest.approx(old["episode_reward"], rel=LEARNED_REL)
        for key in ("critic_loss", "q", "actor_loss"):
            if key in old:
                assert new[key] == pytest.approx(old[key], rel=LEARNED_REL), key
    # The evaluation env is the process's second scene. At 10c6f28 a second scene rendered
    # 1-7 % of pixels 2-7 levels off the first (issue 12); now every scene renders the same
    # pose identically, so the evaluation's actions moved by float noise: approx, not ==.
    (evaluation,) = read(tmp_path / "eval.jsonl")
    (old_eval,) = RECORDING["eval"]
    assert evaluation["step"] == old_eval["step"]
    eval_rel = 1e-4 if SAME_CPU else 0.05  # AVX2: -15.42 against -15.25; AVX-512 without AMX: 2.9 %
    assert evaluation["episode_return"] == pytest.approx(old_eval["episode_reward"], rel=eval_rel)
    # The metres before leaving the road move more (AVX-512 without AMX: 0.30 against 0.36 m,
    # about two steps fewer), so elsewhere they get the learned numbers' 25 %.
    lane_rel = eval_rel if SAME_CPU else LEARNED_REL
    assert evaluation["lane_distance_m"] == pytest.approx(old_eval["lane_distance_m/mean"],
                                                          rel=lane_rel)
