"""Each default has one source: the code (builders' and constructors' signatures, parameter
dataclasses). Config files name keys so the command line can override them; where they also
give a value, it must be the code's, except in a preset that exists to differ."""

import inspect
from pathlib import Path

import gymnasium as gym
import pytest
import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from driving.training.schema import AlgoConfig, lane_env_node
from rewards.registry import REWARDS, builder_names

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = {"goal_published.yaml"}
"""Reward presets that exist to differ from their builder (the seed's published weights)."""


def _compose(*overrides: str):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return compose("train", overrides=list(overrides))


@pytest.mark.parametrize("path", sorted((ROOT / "conf" / "reward").glob("*.yaml")),
                         ids=lambda p: p.name)
def test_reward_presets_restate_their_builders_defaults(path):
    node = yaml.safe_load(path.read_text())
    builder = builder_names()[node.pop("_target_")]
    defaults = {p.name: p.default for p in inspect.signature(builder).parameters.values()}
    assert set(node) <= set(defaults), f"{path.name}: keys the builder lacks"
    differ = {k: (v, defaults[k]) for k, v in node.items() if v != defaults[k]}
    assert (not differ) or path.name in VARIANTS, f"{path.name} disagrees with the code: {differ}"


def test_every_reward_preset_is_a_registered_name():
    names = {p.stem for p in (ROOT / "conf" / "reward").glob("*.yaml")} - {"goal_published"}
    assert names <= set(REWARDS)


def test_algo_schema_defaults_are_the_agents():
    from driving.agents.ddpg import DDPGAgent

    agent = {p.name: p.default for p in inspect.signature(DDPGAgent.__init__).parameters.values()
             if p.default is not inspect.Parameter.empty}
    schema = OmegaConf.to_container(OmegaConf.structured(AlgoConfig))
    shared = set(agent) & set(schema)
    assert {"dropout", "actor_lr", "batch_size", "policy_delay"} <= shared
    assert {k: schema[k] for k in shared} == {k: agent[k] for k in shared}


def test_the_lane_env_config_holds_no_kwarg_of_its_own():
    text = yaml.safe_load((ROOT / "conf" / "env" / "lane_following.yaml").read_text())
    assert "kwargs" not in text, "conf/env/lane_following.yaml restates env kwargs"
    cfg = _compose()
    kwargs = OmegaConf.to_container(cfg.env.kwargs)
    code = lane_env_node()["kwargs"]
    assert kwargs == {k: list(v) if isinstance(v, tuple) else v for k, v in code.items()} or \
        OmegaConf.to_container(OmegaConf.create(code)) == kwargs


def test_plain_train_is_the_state_recipe():
    plain, recipe = _compose(), _compose("+recipe=state")
    assert OmegaConf.to_container(plain) == OmegaConf.to_container(recipe)
    assert plain.obs.kind == "state" and plain.reward._target_.endswith("driving_reward")
    assert plain.env.kwargs.map == "large_loop" and plain.eval.max_episode_steps == 1000


def test_paper_settings_live_only_in_their_presets():
    cfg = _compose("+experiment=paper_td3_modified")
    assert cfg.obs.kind == "pixels" and cfg.reward._target_.endswith("lane_reward")
    assert (cfg.env.kwargs.wheel_low, cfg.env.kwargs.wheel_high) == (0.0, 1.0)


def test_gym_make_gives_the_recipes_task():
    from driving.envs.lane_following import PAPER_TASK
    from driving.training.factory import make_env

    cfg = _compose("+recipe=pixels_drq")
    recipe = make_env(cfg.env, cfg.reward, cfg.obs)
    plain = gym.make("duckdrive/LaneFollowing-v0", reward="driving")
    default = gym.make("duckdrive/LaneFollowing-v0")
    paper = gym.make("duckdrive/LaneFollowing-v0", **PAPER_TASK)
    try:
        for env in (plain, default):
            u, r = env.unwrapped, recipe.unwrapped
            assert env.action_space == recipe.action_space
            assert env.observation_space == recipe.observation_space
            assert env.spec.max_episode_steps == recipe.spec.max_episode_steps == 500
            assert u.map.path == r.map.path and Path(u.map.path).stem == "large_loop"
            assert repr(u.reward) == repr(r.reward)
        assert float(paper.action_space.low[0]) == 0.0 and float(paper.action_space.high[0]) == 1.0
        assert repr(paper.unwrapped.reward) != repr(plain.unwrapped.reward)
    finally:
        for env in (recipe, plain, default, paper):
            env.close()
