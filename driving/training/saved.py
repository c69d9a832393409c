"""A saved run's config read back as data: what a checkpoint or a run folder may ask for.

Sharing a run folder is how users share agents, so nothing read from one is ever executed
or imported. A saved config is checked here before anything is built from it:

- the agent class is picked by name from `AGENTS` and built by calling it with plain values
  that its constructor names (no Hydra `instantiate`, so no nested `_target_` is followed);
- a reward is a registered name or a node whose `_target_` is a registered builder
  (`rewards.registry.builder_names`);
- an expert node may name only a class in `EXPERTS`;
- the env id must already be registered (duckdrive's own and gymnasium's), never the
  `module:Name-v0` form with which gymnasium imports a module;
- every value is a plain None, bool, int, float, str, list or mapping of them.

A file that asks for more is refused with a SavedConfigError naming the file and the key.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from driving.checkpoint import CheckpointError

AGENTS: dict[str, tuple[str, str]] = {
    "driving.agents.td3.TD3Agent": ("driving.agents.td3", "TD3Agent"),
    "driving.agents.ddpg.DDPGAgent": ("driving.agents.ddpg", "DDPGAgent"),
}
"""The agent classes a saved `algo._target_` may name: qualified name -> (module, class)."""

EXPERTS = frozenset({"driving.experts.LaneFollowingController", "driving.experts.GreedyGoalSeeker"})
"""The scripted policies a saved expert node (train.warmup.expert) may name. They are never
built from a saved config; a resume builds its own from the command line's."""

_PLAIN = (type(None), bool, int, float, str)
_MAX_DEPTH = 32


class SavedConfigError(CheckpointError):
    """A saved config asks for something that loading a run must never do."""


def _refuse(source: Any, key: str, why: str) -> SavedConfigError:
    return SavedConfigError(f"{source}: config key {key or '(root)'!r} {why}; refused (a saved "
                            "run is read as data only: nothing in it is imported or executed)")


def _check_plain(value: Any, key: str, source: Any, targets: dict[str, str], depth: int = 0) -> None:
    """Every value plain; every `_target_` collected into `targets` (dotted key -> name)."""
    if depth > _MAX_DEPTH:
        raise _refuse(source, key, f"nests deeper than {_MAX_DEPTH} levels")
    if isinstance(value, _PLAIN):
        return
    if isinstance(value, Mapping):
        for name, item in value.items():
            if not isinstance(name, str):
                raise _refuse(source, key, f"has a non-string key {name!r}")
            sub = f"{key}.{name}" if key else name
            if name == "_target_":
                if not isinstance(item, str):
                    raise _refuse(source, sub, f"is {type(item).__name__}, not a class name")
                targets[sub] = item
            elif name in ("_partial_", "_args_", "_recursive_", "_convert_"):
                raise _refuse(source, sub, "is a Hydra instantiation key")
            _check_plain(item, sub, source, targets, depth + 1)
        return
    if isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            _check_plain(item, f"{key}[{i}]", source, targets, depth + 1)
        return
    raise _refuse(source, key, f"holds a {type(value).__name__}, not a plain value")


def _allowed_target(key: str) -> frozenset[str]:
    from rewards.registry import builder_names

    if key == "algo._target_":
        return frozenset(AGENTS)
    if key == "reward._target_":
        return frozenset(builder_names())
    if key.endswith("expert._target_") or key.endswith("controller._target_"):
        return EXPERTS
    return frozenset()


def check_env_id(env_id: Any, source: Any, key: str = "env.id") -> str:
    """A saved env id, registered already and without gymnasium's `module:` import prefix."""
    import gymnasium as gym

    import driving.envs  # noqa: F401  (registers the duckdrive ids)

    if not isinstance(env_id, str) or not env_id:
        raise _refuse(source, key, f"is {env_id!r}, not an env id")
    if ":" in env_id:
        raise _refuse(source, key, f"is {env_id!r}: the 'module:Name' form makes gymnasium "
                      "import that module")
    if env_id not in gym.registry:
        raise _refuse(source, key, f"is {env_id!r}, which is not a registered env id "
                      "(duckdrive/LaneFollowing-v0, duckdrive/GoalNavigation-v0, ...)")
    return env_id


def check_config(config: Any, source: Any) -> dict:
    """`config` (a saved run's resolved config) if it asks for nothing but data; else a
    SavedConfigError naming `source` and the key."""
    if not isinstance(config, Mapping):
        raise _refuse(source, "", f"is a {type(config).__name__}, not a mapping")
    targets: dict[str, str] = {}
    _check_plain(config, "", source, targets)
    for key, target in targets.items():
        if target not in _allowed_target(key):
            allowed = sorted(_allowed_target(key)) or "none here"
            raise _refuse(source, key, f"names {target!r}, which is not among the classes a "
                          f"saved run may name ({allowed})")
    env = config.get("env")
    if env is not None:
        if not isinstance(env, Mapping):
            raise _refuse(source, "env", "is not a mapping")
        check_env_id(env.get("id"), source)
    reward = config.get("reward")
    if isinstance(reward, str):
        from rewards.registry import REWARDS

        if reward not in REWARDS:
            raise _refuse(source, "reward", f"is {reward!r}, not one of {sorted(REWARDS)}")
    return dict(config)


def build_agent(algo: Any, source: Any, device: str = "cpu") -> Any:
    """The agent of a saved `algo` node, its class from AGENTS, called with the node's values."""
    check_config({"algo": algo}, source)
    node = dict(algo)
    target = node.pop("_target_", None)
    if target is None:
        raise _refuse(source, "algo._target_", "is missing")
    module, name = AGENTS[target]
    cls = getattr(importlib.import_module(module), name)
    params = set()
    for klass in cls.__mro__:
        if "__init__" in vars(klass):
            params |= {p.name for p in inspect.signature(klass.__init__).parameters.values()
                       if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    params.discard("self")
    unknown = sorted(set(node) - params)
    if unknown:
        raise CheckpointError(f"{source} does not fit this run: algo.{unknown[0]} is not a "
                              f"parameter of {target} (unknown: {unknown})")
    node["device"] = device
    return cls(**node)


def check_finite(state: Any, source: Path | str, key: str = "agent") -> None:
    """Refuse a state dict holding NaN or infinite weights (it would act NaN and score as
    whatever the evaluation makes of NaN)."""
    import torch

    if isinstance(state, Mapping):
        for name, item in state.items():
            check_finite(item, source, f"{key}.{name}")
    elif isinstance(state, (list, tuple)):
        for i, item in enumerate(state):
            check_finite(item, source, f"{key}[{i}]")
    elif isinstance(state, torch.Tensor) and state.is_floating_point():
        if not bool(torch.isfinite(state).all()):
            raise CheckpointError(f"checkpoint {source}: {key} holds NaN or infinite values "
                                  "(a diverged run); refused")
