"""Env inputs checked once: parameter dataclasses from config nodes, maps, and actions."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import fields
from typing import Any

import numpy as np

from driving.world.generate import MapSpec, parse_generated
from driving.world.map import Map, load_map


def params_from(cls, node: Mapping | None, where: str):
    """cls(**node), lists turned into tuples; an unknown key is an error naming `where`."""
    node = dict(node or {})
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(node) - names)
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown}; known: {sorted(names)}")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in node.items()})


def checked_action(action, low, high) -> np.ndarray:
    """A 2-value float32 action clipped to [low, high]; a wrong shape or NaN is an error."""
    action = np.asarray(action, dtype=np.float32).reshape(-1)
    if action.shape != (2,):
        raise ValueError(f"action must have 2 values, got shape {action.shape}")
    if not np.all(np.isfinite(action)):
        raise ValueError(f"action must be finite, got {action}")
    return np.clip(action, low, high)


class MapSource:
    """Where an env's maps come from (env.kwargs.map): one map, a list of them, or a generator
    spec ({split: train, size: [6, 8]}: MapSpec's fields, `size` a square size range).

    A list is loaded when the env is made (a bad name fails there, not at the 1,000th reset);
    `draw` picks an episode's map with the env's np_random. One map, or a list of one, draws
    nothing, so its seeded episodes stay what they were.
    """

    def __init__(self, value: Any, strict: bool = False):
        self.spec: MapSpec | None = None
        self.maps: list[Map] = []
        if isinstance(value, MapSpec):
            self.spec = value
        elif isinstance(value, Mapping):
            self.spec = _map_spec(dict(value))
        elif isinstance(value, (str, os.PathLike, Map)):
            self.maps = [load_episode_map(value, strict)]
        elif isinstance(value, Sequence):
            if not value:
                raise ValueError("env.map: an empty list of maps")
            self.maps = [load_episode_map(v, strict) for v in value]
        else:
            raise ValueError("env.map: a map name, a path, a list of them or a generator spec "
                             f"({{split: train, size: [6, 8]}}), got {value!r}")

    @property
    def fixed(self) -> bool:
        """One map for every episode."""
        return self.spec is None and len(self.maps) == 1

    def first(self) -> Map:
        """The map the env is built on, before its first reset draws one."""
        return self.maps[0] if self.spec is None else self.spec.draw(np.random.default_rng(0))

    def draw(self, rng: np.random.Generator) -> Map:
        """An episode's map, drawn with `rng`."""
        if self.spec is not None:
            return self.spec.draw(rng)
        return self.maps[int(rng.integers(len(self.maps)))]


def load_episode_map(value: Any, strict: bool = False) -> Map:
    """A Map, a shipped map's name, a generated map's name ("test:1000007") or a YAML path."""
    if isinstance(value, Map):
        return value
    if not isinstance(value, (str, os.PathLike)):
        raise ValueError(f"env.map: a map name or path, got {value!r}")
    generated = parse_generated(str(value))
    if generated is not None:
        spec, seed = generated
        return spec.load(seed)
    return load_map(value, strict=strict)


def _map_spec(node: dict) -> MapSpec:
    """A MapSpec from a config node; `size` stands for a width and a height range alike."""
    if "size" in node:
        size = node.pop("size")
        node.setdefault("width", size)
        node.setdefault("height", size)
    names = {f.name for f in fields(MapSpec)}
    unknown = sorted(set(node) - names)
    if unknown:
        raise ValueError(f"env.map: unknown generator field(s) {unknown}; known: "
                         f"{sorted(names | {'size'})}")
    try:
        return MapSpec(**{k: tuple(v) if isinstance(v, Sequence) and not isinstance(v, str) else v
                          for k, v in node.items()})
    except ValueError as err:
        raise ValueError(f"env.map: {err}") from err
