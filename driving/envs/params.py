"""Env inputs checked once: parameter dataclasses from config nodes, and actions."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields

import numpy as np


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
