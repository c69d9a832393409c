"""Rewards by name: what `gym.make(..., reward="tile_penalty", reward_kwargs={...})` resolves.

A reward spec is one of: a built reward (anything with `compute` and `reset`), a
registered name, or a mapping with `_target_` naming a builder inside this
package (a Hydra node, resolved without Hydra so envs stay config-free and
vector-env workers can build their own reward from plain data).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from rewards.base import Reward
from rewards.epuck import epuck_reward
from rewards.goal import goal_reward
from rewards.lane import lane_reward
from rewards.progress import driving_reward, progress_reward
from rewards.tile_penalty import driving_tile_penalty_reward, tile_penalty_reward

REWARDS: dict[str, Callable[..., Reward]] = {
    "driving": driving_reward,
    "driving_tile_penalty": driving_tile_penalty_reward,
    "lane": lane_reward,
    "tile_penalty": tile_penalty_reward,
    "progress": progress_reward,
    "goal": goal_reward,
    "epuck": epuck_reward,
}

WORLDS: dict[Callable[..., Reward], str] = {
    lane_reward: "lane", tile_penalty_reward: "lane", progress_reward: "lane",
    driving_reward: "lane", driving_tile_penalty_reward: "lane",
    goal_reward: "goal", epuck_reward: "goal",
}
"""The world each builder's terms read: "lane" (lane pose, tiles) or "goal" (goal distance,
range readings). A lane reward on the goal arena would see no lane and pay only its terminal."""


def builder_names() -> dict[str, Callable[..., Reward]]:
    """The `_target_` names a reward node may give: each registered builder's qualified name."""
    return {f"{b.__module__}.{b.__name__}": b for b in REWARDS.values()}


def _builder(target: str) -> Callable[..., Reward]:
    """The registered builder `target` names. Nothing is imported by name: a reward node comes
    from config files and saved runs, which must never choose code to run."""
    builders = builder_names()
    if target not in builders:
        raise ValueError(f"reward _target_ {target!r} is not a registered reward builder "
                         f"(one of {sorted(builders)})")
    return builders[target]


def world_of(spec: str | Mapping[str, Any]) -> str | None:
    """The world of a reward name or `_target_` node ("lane" or "goal"; None: not a registered
    builder)."""
    builder = REWARDS.get(spec) if isinstance(spec, str) else _builder(str(spec["_target_"]))
    return WORLDS.get(builder) if builder is not None else None


def _check_world(builder: Callable[..., Reward], name: str, world: str | None) -> None:
    own = WORLDS.get(builder)
    if world is not None and own is not None and own != world:
        fits = sorted(n for n, b in REWARDS.items() if WORLDS.get(b) == world)
        raise ValueError(f"reward {name!r} is a {own}-world reward and this env is the {world} "
                         f"world (its terms would read nothing here); use one of {fits}")


def make_reward(spec: Any, kwargs: Mapping[str, Any] | None = None, default: str = "lane",
                world: str | None = None) -> Reward:
    """A built reward from `spec` (see the module docstring); None builds `default`.

    world: the env's world ("lane" or "goal"); a registered builder of the other world is
    an error."""
    kwargs = dict(kwargs or {})
    if spec is None:
        spec = default
    if hasattr(spec, "compute") and hasattr(spec, "reset"):
        if kwargs:
            raise ValueError("reward_kwargs given with a reward object that is already built")
        return spec
    if isinstance(spec, str):
        if spec not in REWARDS:
            raise ValueError(f"reward {spec!r} is not one of {sorted(REWARDS)}")
        _check_world(REWARDS[spec], spec, world)
        return REWARDS[spec](**kwargs)
    if isinstance(spec, Mapping):
        node = dict(spec)
        if "_target_" not in node:
            raise ValueError(f"reward config {node}: field '_target_' is missing")
        target = str(node.pop("_target_"))
        builder = _builder(target)
        _check_world(builder, target, world)
        return builder(**node, **kwargs)
    raise TypeError(f"reward must be a name, a config mapping or a reward object, got {type(spec).__name__}")
