"""Build a parameter dataclass from a config node, naming the config field on a typo."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields


def params_from(cls, node: Mapping | None, where: str):
    """cls(**node), lists turned into tuples; an unknown key is an error naming `where`."""
    node = dict(node or {})
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(node) - names)
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown}; known: {sorted(names)}")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in node.items()})
