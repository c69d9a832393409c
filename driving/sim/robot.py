"""Differential-drive robot: wheel commands -> (v, omega) -> pose, integrated exactly."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class RobotParams:
    wheel_baseline: float = 0.102
    """Distance between the wheels, metres (Duckiebot)."""
    max_wheel_speed: float = 1.2
    """Wheel ground speed at command 1, m/s."""
    length: float = 0.18
    """Footprint length, metres."""
    width: float = 0.15
    """Footprint width, metres."""
    footprint_offset: float = 0.02
    """Footprint centre ahead of the axle centre, metres (the axle is behind the middle)."""


@dataclass
class RobotState:
    x: float = 0.0
    y: float = 0.0
    heading: float = 0.0
    v: float = 0.0
    omega: float = 0.0


def wheel_velocities(left: float, right: float, p: RobotParams) -> tuple[float, float]:
    """(v, omega) of wheel commands in [-1, 1]."""
    vl = max(-1.0, min(1.0, left)) * p.max_wheel_speed
    vr = max(-1.0, min(1.0, right)) * p.max_wheel_speed
    return 0.5 * (vl + vr), (vr - vl) / p.wheel_baseline


def integrate(s: RobotState, v: float, omega: float, dt: float) -> RobotState:
    """Exact pose after driving at constant (v, omega) for dt (an arc, or a line)."""
    th = s.heading
    if abs(omega) < 1e-9:
        x, y = s.x + v * dt * math.cos(th), s.y + v * dt * math.sin(th)
    else:
        th1 = th + omega * dt
        x = s.x + v / omega * (math.sin(th1) - math.sin(th))
        y = s.y - v / omega * (math.cos(th1) - math.cos(th))
        th = th1
    th = math.atan2(math.sin(th), math.cos(th))
    return RobotState(x, y, th, v, omega)


def footprint_corners(x: float, y: float, heading: float, length: float, width: float,
                      offset: float = 0.0):
    """4 x 2 corners of an oriented box centred `offset` ahead of (x, y)."""
    c, s = math.cos(heading), math.sin(heading)
    cx, cy = x + offset * c, y + offset * s
    hl, hw = length / 2, width / 2
    return [(cx + dx * c - dy * s, cy + dx * s + dy * c)
            for dx, dy in ((hl, hw), (hl, -hw), (-hl, -hw), (-hl, hw))]
