"""The moving parts of community maps (env.kwargs.movers): walking duckies, driving duckiebots.

A map object with `static: false` moves, as in gym-duckietown: a duckie walks
back and forth along its heading (a pedestrian crossing the road), pausing at
each end; a duckiebot drives along the lane it stands in (pure pursuit of its
right-lane centre a little ahead) and stops where the lane ends. Both collide
with the robot like any obstacle (their footprint is the map object's). Movers
draw from the env's RNG only at reset (the pauses), so maps without movers
consume no randomness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from driving.sim.robot import footprint_corners
from driving.world.lanes import LaneGeometry
from driving.world.map import MapObject

MOVING_KINDS = ("duckie", "duckiebot")


@dataclass(frozen=True)
class MoverParams:
    enabled: bool = True
    """Objects marked `static: false` move (what the map asks); false: they stand, still solid."""
    duckie_speed: float = 0.1
    """Walking speed, m/s."""
    duckie_walk_distance: float = 0.585
    """Metres a duckie walks before it turns back (one tile: across the road)."""
    duckie_pause_s: tuple[float, float] = (0.5, 2.0)
    """Seconds a duckie waits at each end, drawn per pause range at reset."""
    duckiebot_speed: float = 0.2
    """Driving speed, m/s."""
    duckiebot_lookahead: float = 0.1
    """Metres ahead along its lane a duckiebot steers toward."""


@dataclass
class Mover:
    index: int
    """The object's index in the map's (and the scene's) object list."""
    obj: MapObject
    x: float
    y: float
    heading: float
    walked: float = 0.0
    wait: float = 0.0
    pause: float = 0.0

    def corners(self) -> np.ndarray:
        return np.array(footprint_corners(self.x, self.y, self.heading, *self.obj.footprint))


class Movers:
    """Every moving object of a map, stepped with the robot."""

    def __init__(self, objects: list[tuple[int, MapObject]], geometry: LaneGeometry,
                 params: MoverParams):
        self.params, self.geometry = params, geometry
        self._objects = [(k, o) for k, o in objects
                         if params.enabled and not o.static and o.base_kind in MOVING_KINDS]
        self.movers: list[Mover] = []
        self.reset(None)

    @property
    def indices(self) -> set[int]:
        return {k for k, _ in self._objects}

    def reset(self, rng: np.random.Generator | None) -> None:
        """Back to the map's poses; the duckies' pauses drawn from `rng`."""
        lo, hi = self.params.duckie_pause_s
        self.movers = []
        for k, o in self._objects:
            pause = float(rng.uniform(lo, hi)) if rng is not None and o.base_kind == "duckie" else lo
            self.movers.append(Mover(k, o, o.x, o.y, o.heading, pause=pause))

    def step(self, dt: float) -> None:
        for m in self.movers:
            if m.obj.base_kind == "duckie":
                self._walk(m, dt)
            else:
                self._drive(m, dt)

    def _walk(self, m: Mover, dt: float) -> None:
        if m.wait > 0:
            m.wait = max(0.0, m.wait - dt)
            return
        d = min(self.params.duckie_speed * dt, self.params.duckie_walk_distance - m.walked)
        m.x += d * math.cos(m.heading)
        m.y += d * math.sin(m.heading)
        m.walked += d
        if m.walked >= self.params.duckie_walk_distance - 1e-9:
            m.walked, m.wait = 0.0, m.pause
            m.heading = math.atan2(math.sin(m.heading + math.pi), math.cos(m.heading + math.pi))

    def _drive(self, m: Mover, dt: float) -> None:
        lp = self.geometry.lane_pose((m.x, m.y), m.heading)
        if lp is None:
            return  # off its lane (or at a dead end): it stands
        la = self.params.duckiebot_lookahead
        tx, ty = lp.point[0] + la * lp.tangent[0], lp.point[1] + la * lp.tangent[1]
        m.heading = math.atan2(ty - m.y, tx - m.x)
        d = self.params.duckiebot_speed * dt
        m.x += d * math.cos(m.heading)
        m.y += d * math.sin(m.heading)

    def boxes(self) -> list[np.ndarray]:
        return [m.corners() for m in self.movers]

    def centres(self) -> np.ndarray:
        return np.array([[m.x, m.y] for m in self.movers]).reshape(-1, 2)
