"""Footprint collisions (separating axis test on oriented boxes) and proximity penalty."""

from __future__ import annotations

import numpy as np


def _axes(box: np.ndarray) -> np.ndarray:
    e = np.stack([box[1] - box[0], box[3] - box[0]])
    return e / np.linalg.norm(e, axis=1, keepdims=True)


def boxes_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """True when two convex quads (4 x 2 corners) overlap."""
    for axis in np.concatenate([_axes(a), _axes(b)]):
        pa, pb = a @ axis, b @ axis
        if pa.max() < pb.min() or pb.max() < pa.min():
            return False
    return True


def proximity_penalty(xy: np.ndarray, agent_radius: float, centres: np.ndarray,
                      radii: np.ndarray) -> float:
    """C <= 0: minus the summed overlap (metres) of the agent's and objects' safety circles."""
    if len(centres) == 0:
        return 0.0
    d = np.linalg.norm(centres - xy[None], axis=1)
    overlap = np.clip(agent_radius + radii - d, 0.0, None)
    return -float(overlap.sum())
