"""The camera's lens: pinhole (default) or the Duckiebot's distorting wide-angle lens.

A distorted image cannot be drawn by a pinhole rasteriser directly, so the scene
renders a wider pinhole image that covers every ray of the distorted one and a
precomputed map (cv2.remap) resamples it at the observation size. The map is
built once per lens: each output pixel is undistorted to its normalised ray
(OpenCV's model, so the calibration files of a real Duckiebot apply as they are)
and the ray is projected into the wide render.

Models, as in OpenCV and ROS camera_info:
- radtan (plumb_bob): D = (k1, k2, p1, p2, k3);
- equidistant (OpenCV's fisheye): D = (k1, k2, k3, k4), r_d = theta (1 + k1 theta^2 + ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

MODELS = ("pinhole", "radtan", "equidistant")
MAX_RENDER_SIDE = 2048
"""The widest pinhole render a lens may ask for (a near-180-degree lens would ask for more)."""


@dataclass(frozen=True)
class LensParams:
    model: str = "pinhole"
    """pinhole (the default: no distortion, fov from camera.fov_y_deg) | radtan | equidistant."""
    fx: float = 305.5718893575089
    """Focal length in pixels of the calibration image (gym-duckietown's DB18 calibration)."""
    fy: float = 308.8338858195428
    cx: float = 303.0797142544728
    """Principal point in pixels of the calibration image."""
    cy: float = 231.8845403702499
    distortion: tuple[float, ...] = (-0.2, 0.0305, 0.0005859930422629722, -0.0006697840226199427, 0.0)
    """radtan: (k1, k2, p1, p2, k3); equidistant: (k1, k2, k3, k4)."""
    calib_width: int = 640
    """Size of the image the calibration was made at; K scales to the observation size."""
    calib_height: int = 480
    oversample: float = 1.5
    """Pixels of the wide pinhole render per output pixel at the image centre (sharper, slower)."""
    max_render_factor: float = 4.0
    """The wide render is at most this many times the output's width and height: a pinhole
    covering a fisheye's rays spends most of its pixels at the rim (DB18's K with the
    equidistant model asked for 1046 x 760 at 160 x 120, 41 ms a step); past it the centre
    gets fewer than `oversample` pixels."""


class Lens:
    """A distorting lens at one output size: its wide pinhole render and the remap into it."""

    def __init__(self, params: LensParams, width: int, height: int):
        if params.model not in MODELS[1:]:
            raise ValueError(f"camera.lens.model: {params.model!r} is not one of {MODELS}")
        need = 5 if params.model == "radtan" else 4
        if len(params.distortion) != need:
            raise ValueError(f"camera.lens.distortion: the {params.model} model takes {need} "
                             f"coefficients, got {len(params.distortion)}")
        for name in ("oversample", "max_render_factor"):
            if not getattr(params, name) > 0:
                raise ValueError(f"camera.lens.{name}: must be > 0, got {getattr(params, name)}")
        self.params, self.width, self.height = params, int(width), int(height)
        sx, sy = width / params.calib_width, height / params.calib_height
        self.K = np.array([[params.fx * sx, 0, params.cx * sx], [0, params.fy * sy, params.cy * sy],
                           [0, 0, 1]], np.float64)
        self.D = np.array(params.distortion, np.float64)
        rays = self.rays(*np.meshgrid(np.arange(width, dtype=np.float64),
                                      np.arange(height, dtype=np.float64)))
        if not np.all(np.isfinite(rays)):
            raise ValueError("camera.lens: the distortion does not invert over the whole image "
                             "(a ray at or past 90 degrees); check the coefficients")
        # Square pixels of focal f in a render centred on the optical axis.
        self.f = params.oversample * min(self.K[0, 0], self.K[1, 1])
        half_w, half_h = np.abs(rays[..., 0]).max(), np.abs(rays[..., 1]).max()
        self.f = min(self.f, (params.max_render_factor * width / 2 - 2) / half_w,
                     (params.max_render_factor * height / 2 - 2) / half_h)
        rw, rh = 2 * math.ceil(self.f * half_w + 1), 2 * math.ceil(self.f * half_h + 1)
        if max(rw, rh) > MAX_RENDER_SIDE:
            raise ValueError(f"camera.lens: its rays need a {rw} x {rh} pinhole render (over "
                             f"{MAX_RENDER_SIDE}); lower camera.lens.oversample")
        self.render_size = (rw, rh)
        self.fov_y_deg = math.degrees(2 * math.atan(rh / 2 / self.f))
        """The vertical field of view of the wide render (pybullet's computeProjectionMatrixFOV)."""
        self.map_x, self.map_y = self.render_pixel(rays)

    def rays(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Normalised rays (x right, y down, z = 1) of distorted pixels (u, v): ... x 2."""
        pts = np.stack([u, v], axis=-1).reshape(-1, 1, 2)
        if self.params.model == "radtan":
            # Iterated to convergence: the default 5 iterations leave ~0.01 px at the corners.
            out = cv2.undistortPoints(pts, self.K, self.D, None, None, None,
                                      (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-9))
        else:
            out = cv2.fisheye.undistortPoints(pts, self.K, self.D)
        return out.reshape(*np.shape(u), 2)

    def distorted_pixel(self, rays: np.ndarray) -> np.ndarray:
        """Where normalised rays (... x 2) land in the distorted image, pixels (the forward model)."""
        pts = np.asarray(rays, np.float64).reshape(-1, 1, 2)
        obj = np.concatenate([pts, np.ones((len(pts), 1, 1))], axis=2)
        zero = np.zeros(3)
        if self.params.model == "radtan":
            out, _ = cv2.projectPoints(obj, zero, zero, self.K, self.D)
        else:
            out, _ = cv2.fisheye.projectPoints(obj, zero, zero, self.K, self.D)
        return out.reshape(np.shape(rays))

    def render_pixel(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel (OpenCV centres) of normalised rays in the wide pinhole render, as float32 maps."""
        rw, rh = self.render_size
        mx = self.f * rays[..., 0] + rw / 2 - 0.5
        my = self.f * rays[..., 1] + rh / 2 - 0.5
        return mx.astype(np.float32), my.astype(np.float32)

    def distort(self, wide: np.ndarray) -> np.ndarray:
        """The observation-size distorted image of a wide pinhole render."""
        return cv2.remap(wide, self.map_x, self.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

    def undistort_maps(self) -> tuple[np.ndarray, np.ndarray]:
        """Maps that resample a distorted observation into a pinhole one of the same K and size."""
        size = (self.width, self.height)
        if self.params.model == "radtan":
            return cv2.initUndistortRectifyMap(self.K, self.D, None, self.K, size, cv2.CV_32FC1)
        return cv2.fisheye.initUndistortRectifyMap(self.K, self.D, np.eye(3), self.K, size,
                                                   cv2.CV_32FC1)
