"""Footprint collisions (separating axis test on oriented boxes) and proximity penalty."""

from __future__ import annotations

import math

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


def point_clearance(x: float, y: float, solids) -> float:
    """Distance from a point to the nearest solid's surface (negative inside), metres.

    `solids`: objects with kind ("box" | "cylinder"), x, y, heading, length, width.
    """
    best = math.inf
    for s in solids:
        dx, dy = x - s.x, y - s.y
        if s.kind == "cylinder":
            d = math.hypot(dx, dy) - s.length / 2
        else:
            c, sn = math.cos(s.heading), math.sin(s.heading)
            lx, ly = abs(c * dx + sn * dy) - s.length / 2, abs(-sn * dx + c * dy) - s.width / 2
            d = math.hypot(max(lx, 0.0), max(ly, 0.0)) + min(max(lx, ly), 0.0)
        best = min(best, d)
    return best


def box_circle_overlap(box: np.ndarray, cx: float, cy: float, r: float) -> bool:
    """True when a quad (4 x 2 corners, a rectangle) and a circle overlap."""
    centre = box.mean(axis=0)
    ex, ey = box[0] - box[3], box[0] - box[1]  # along the heading, across it
    lx, ly = np.linalg.norm(ex), np.linalg.norm(ey)
    d = np.array([cx, cy]) - centre
    u, v = abs(d @ ex / lx) - lx / 2, abs(d @ ey / ly) - ly / 2
    return math.hypot(max(u, 0.0), max(v, 0.0)) + min(max(u, v), 0.0) < r


def footprint_hits(footprint: np.ndarray, x: float, y: float, reach: float, solids,
                   corners_of) -> bool:
    """True when a footprint quad centred near (x, y) (within `reach`) overlaps a solid;
    `corners_of(solid)` gives a box solid's 4 x 2 corners."""
    for s in solids:
        if math.hypot(x - s.x, y - s.y) > reach + s.radius:
            continue
        if s.kind == "cylinder":
            if box_circle_overlap(footprint, s.x, s.y, s.length / 2):
                return True
        elif boxes_overlap(footprint, np.asarray(corners_of(s))):
            return True
    return False
