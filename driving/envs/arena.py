"""Goal-navigation arenas: floor maps, walls, obstacle layouts, free starts and goals.

Pure geometry on `Solid`s (boxes and upright cylinders) with a numpy generator:
no pybullet, no env. GoalNavigationEnv draws its layouts here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from driving.sim.collision import point_clearance
from driving.sim.sensors import Solid
from driving.world.map import Map, parse_map

DEFAULT_TILE_SIZE = 0.585
"""Tile size of a generated floor arena (the Duckietown tile, as in nearly every map)."""


@dataclass(frozen=True)
class ObstacleParams:
    boxes: int = 3
    """Box obstacles."""
    cylinders: int = 3
    """Cylinder obstacles."""
    box_size: tuple[float, float] = (0.3, 0.3)
    """Box length and width, metres."""
    cylinder_diameter: float = 0.25
    """Metres."""
    height: float = 0.25
    """Metres (above the sensors' ray plane)."""
    gap: float = 0.4
    """Least free space between the bounding circles of two obstacles, metres."""
    margin: float = 0.25
    """Least free space between an obstacle's bounding circle and the walls, metres."""
    randomize: bool = True
    """Re-place the obstacles every episode (seed 000); false: one layout from layout_seed (seed 001)."""
    layout_seed: int = 0
    """Seed of the fixed layout."""


def floor_map(width_m: float, height_m: float, tile_size: float = DEFAULT_TILE_SIZE) -> Map:
    """A floor-only map of whole tiles covering at least width_m x height_m."""
    w = max(1, math.ceil(width_m / tile_size - 1e-9))
    h = max(1, math.ceil(height_m / tile_size - 1e-9))
    return parse_map({"tile_size": tile_size, "tiles": [["floor"] * w for _ in range(h)]},
                     name=f"arena_{w}x{h}")


def wall_solids(extent: tuple[float, float], thickness: float, height: float) -> tuple[Solid, ...]:
    """Four walls just outside a w x h arena."""
    w, h = extent
    t = float(thickness)
    return (Solid("box", w / 2, -t / 2, 0.0, w + 2 * t, t, height),
            Solid("box", w / 2, h + t / 2, 0.0, w + 2 * t, t, height),
            Solid("box", -t / 2, h / 2, 0.0, t, h, height),
            Solid("box", w + t / 2, h / 2, 0.0, t, h, height))


def place_obstacles(rng: np.random.Generator, params: ObstacleParams, extent: tuple[float, float],
                    keep_out: list[tuple[float, float, float]]) -> tuple[Solid, ...]:
    """Obstacles apart from each other, the walls and the keep-out circles (x, y, r)."""
    w, h = extent
    placed: list[Solid] = []
    kinds = ["box"] * params.boxes + ["cylinder"] * params.cylinders
    for kind in kinds:
        size = params.box_size if kind == "box" else (params.cylinder_diameter,) * 2
        proto = Solid(kind, 0.0, 0.0, 0.0, float(size[0]), float(size[1]), params.height)
        r, m = proto.radius, params.margin
        lo_x, hi_x, lo_y, hi_y = m + r, w - m - r, m + r, h - m - r
        if lo_x > hi_x or lo_y > hi_y:
            raise ValueError(f"env.obstacles: a {kind} of radius {r:.2f} m with margin "
                             f"{m} m does not fit a {w:.2f} x {h:.2f} m arena")
        for _ in range(200):
            x, y = rng.uniform(lo_x, hi_x), rng.uniform(lo_y, hi_y)
            heading = rng.uniform(-math.pi, math.pi) if kind == "box" else 0.0
            if all(math.hypot(x - s.x, y - s.y) > r + s.radius + params.gap for s in placed) and \
                    all(math.hypot(x - kx, y - ky) > r + kr for kx, ky, kr in keep_out):
                placed.append(Solid(kind, float(x), float(y), float(heading), proto.length,
                                    proto.width, proto.height))
                break
        else:
            raise RuntimeError(
                f"env.obstacles: could not place {len(kinds)} obstacles with gap {params.gap} m in "
                f"a {w:.2f} x {h:.2f} m arena; lower obstacles.boxes/cylinders or gap")
    return tuple(placed)


def is_free(x: float, y: float, clearance: float, extent: tuple[float, float], solids) -> bool:
    """Inside the arena by `clearance` and that far from every solid."""
    w, h = extent
    inside = clearance <= x <= w - clearance and clearance <= y <= h - clearance
    return inside and point_clearance(x, y, solids) >= clearance


def sample_start(rng: np.random.Generator, extent, solids, clearance: float
                 ) -> tuple[float, float, float] | None:
    """A free pose with a uniform heading (None after 200 tries)."""
    w, h = extent
    for _ in range(200):
        x, y = rng.uniform(0, w), rng.uniform(0, h)
        if is_free(x, y, clearance, extent, solids):
            return float(x), float(y), float(rng.uniform(-math.pi, math.pi))
    return None


def sample_goal(rng: np.random.Generator, start, lo: float, hi: float, extent, solids,
                clearance: float) -> tuple[float, float] | None:
    """A free point lo..hi metres from the start (None after 300 tries)."""
    for _ in range(300):
        d, a = rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi)
        x, y = start[0] + d * math.cos(a), start[1] + d * math.sin(a)
        if is_free(x, y, clearance, extent, solids):
            return float(x), float(y)
    return None
