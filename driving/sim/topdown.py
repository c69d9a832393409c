"""The top-down drawing both envs' videos use: world metres onto an image, x east, y up.

A pixel is ((x - x0) * scale, (y0 - y) * scale): (x0, y0) is the world point at the
image's top-left corner. The envs choose the background (the baked map texture,
or a plain floor) and what to draw on it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

Colour = tuple[int, int, int]


class TopDown:
    def __init__(self, background: np.ndarray, x0: float, y0: float, scale: float):
        self.image = np.ascontiguousarray(background.copy())
        self.x0, self.y0, self.scale = float(x0), float(y0), float(scale)

    def px(self, xy) -> np.ndarray:
        """(N, 2) int32 pixel columns and rows of world points."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return np.round(np.stack([(xy[:, 0] - self.x0) * self.scale,
                                  (self.y0 - xy[:, 1]) * self.scale], 1)).astype(np.int32)

    def _pt(self, xy) -> tuple[int, int]:
        return tuple(int(v) for v in self.px(xy)[0])

    def polygon(self, corners: Sequence, colour: Colour) -> None:
        cv2.fillPoly(self.image, [self.px(corners)], colour, cv2.LINE_AA)

    def circle(self, xy, radius_m: float, colour: Colour, thickness: int = -1, min_px: int = 1) -> None:
        radius = max(min_px, int(round(radius_m * self.scale)))
        cv2.circle(self.image, self._pt(xy), radius, colour, thickness, cv2.LINE_AA)

    def line(self, a, b, colour: Colour) -> None:
        cv2.line(self.image, self._pt(a), self._pt(b), colour, 1, cv2.LINE_AA)

    def polyline(self, points: Sequence, colour: Colour) -> None:
        if len(points) > 1:
            cv2.polylines(self.image, [self.px(points)], False, colour, 1, cv2.LINE_AA)

    def robot(self, corners: Sequence, x: float, y: float, heading: float, colour: Colour,
              nose_m: float) -> None:
        """The robot's footprint and a white line along its heading."""
        self.polygon(corners, colour)
        self.line((x, y), (x + nose_m * math.cos(heading), y + nose_m * math.sin(heading)),
                  (255, 255, 255))
