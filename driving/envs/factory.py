"""Build an env from the Hydra `env`, `reward` and `obs` config nodes.

The workspace, the evaluator and the frame collector all build envs here, so a
run trains and evaluates on exactly the same env (same renderer, same size).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from omegaconf import DictConfig, OmegaConf


def _plain(node: Any) -> dict:
    if node is None:
        return {}
    if isinstance(node, DictConfig):
        return OmegaConf.to_container(node, resolve=True)  # type: ignore[return-value]
    return dict(node)


def make_env(env_cfg: Any, reward_cfg: Any = None, obs_cfg: Any = None,
             render_mode: str | None = None) -> gym.Env:
    """Return a ready env.

    env_cfg: {id: gymnasium id, kwargs: {...}, max_episode_steps: optional}.
    reward_cfg: a `_target_` node for a reward (envs that take one) or None.
    obs_cfg: {kind: pixels|vector|encoded, height, width, checkpoint}.
    """
    env_cfg = _plain(env_cfg)
    obs = _plain(obs_cfg)
    env_id = env_cfg.get("id")
    if not env_id:
        raise ValueError("env config: field 'id' is missing (e.g. duckdrive/LaneFollowing-v0)")
    kwargs = dict(env_cfg.get("kwargs") or {})
    if env_id.startswith("duckdrive/"):
        import driving.envs  # noqa: F401  (registers the duckdrive ids)

        if reward_cfg is not None:
            kwargs["reward"] = build_reward(reward_cfg)
        if obs.get("kind") in ("pixels", "encoded"):
            kwargs.setdefault("obs_height", int(obs.get("height", 120)))
            kwargs.setdefault("obs_width", int(obs.get("width", 160)))
    make_kwargs = {}
    if env_cfg.get("max_episode_steps"):
        make_kwargs["max_episode_steps"] = int(env_cfg["max_episode_steps"])
    env = gym.make(env_id, render_mode=render_mode, **make_kwargs, **kwargs)
    if obs.get("kind") == "encoded":
        from driving.envs.wrappers import EncodeObservation

        env = EncodeObservation(env, checkpoint=obs["checkpoint"], device=obs.get("device", "cpu"))
    return env


def build_reward(reward_cfg: Any):
    """Instantiate a reward from its `_target_` config node."""
    from hydra.utils import instantiate

    node = reward_cfg if isinstance(reward_cfg, DictConfig) else OmegaConf.create(reward_cfg)
    if "_target_" not in node:
        raise ValueError("reward config: field '_target_' is missing")
    return instantiate(node, _convert_="all")
