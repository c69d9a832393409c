"""The robot's forward camera: pose on the robot and pybullet view/projection matrices."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class CameraParams:
    height: float = 0.108
    """Camera height above the floor, metres (Duckiebot)."""
    forward: float = 0.066
    """Camera ahead of the axle centre, metres."""
    lateral: float = 0.0
    """Camera left of the robot's centre line, metres (domain randomisation jitters it)."""
    tilt_deg: float = 19.15
    """Downward pitch, degrees."""
    fov_y_deg: float = 75.0
    """Vertical field of view, degrees."""
    native_height: int = 480
    native_width: int = 640
    near: float = 0.01
    far: float = 8.0


def view_matrix(p, x: float, y: float, heading: float, cam: CameraParams) -> list[float]:
    """pybullet view matrix of the camera on a robot at (x, y, heading)."""
    c, s = math.cos(heading), math.sin(heading)
    tilt = math.radians(cam.tilt_deg)
    eye = (x + cam.forward * c - cam.lateral * s, y + cam.forward * s + cam.lateral * c, cam.height)
    fwd = (c * math.cos(tilt), s * math.cos(tilt), -math.sin(tilt))
    up = (c * math.sin(tilt), s * math.sin(tilt), math.cos(tilt))
    target = (eye[0] + fwd[0], eye[1] + fwd[1], eye[2] + fwd[2])
    return p.computeViewMatrix(eye, target, up)


def projection_matrix(p, width: int, height: int, cam: CameraParams) -> list[float]:
    return p.computeProjectionMatrixFOV(cam.fov_y_deg, width / height, cam.near, cam.far)
