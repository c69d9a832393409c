"""One episode's look of a scene: what domain randomisation drew, in render terms.

The env draws an Appearance from its seeded RNG (driving/envs/randomization.py)
and the scene applies it. What pybullet's renderers honour was measured here
(EGL projective-texture path and TinyRenderer, 160 x 120): `lightDirection`
changes the shading of the ground and of objects; `lightColor`,
`lightAmbientCoeff`, `lightDiffuseCoeff` and `lightSpecularCoeff` change no
pixel without shadows (and shadows cost a 4096^2 shadow map a frame). So light
colour and intensity multiply every body's rgbaColor instead (what a coloured
light does to a matte surface), which both renderers honour for the ground quad
(its rgbaColor multiplies its texture) and EGL honours for objects.

Ground, paint and grass colours are changed on the rendered ground pixels (the
segmentation mask says which), not in the texture: reloading a map-sized texture
each episode would leak it (the EGL plugin never frees one). A 32^3 colour
lookup table moves each baked colour (asphalt, grass, floor, white, yellow, red)
to its drawn colour by a per-channel ratio, so the lighting's shading stays.
Texture noise is a world-anchored field warped into the image by the ground
plane's homography, so it moves with the floor, not with the camera.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from driving.sim import textures
from driving.sim.camera import CameraParams

BAKED_PALETTE = {"asphalt": textures.ASPHALT, "grass": textures.GRASS, "floor": textures.FLOOR,
                 "white": textures.WHITE, "yellow": textures.YELLOW, "red": textures.RED}
"""The colours the ground texture is baked with, by name (the keys of Appearance.ground_colours)."""
LUT_BITS = 5
PALETTE_SIGMA = 30.0
"""Colour distance (RGB levels) over which a rendered colour belongs to a baked one (soft)."""


@dataclass(frozen=True)
class Distractor:
    """A body of the scene's distractor pool placed for one episode (off the road)."""

    x: float
    y: float
    heading: float
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True)
class Appearance:
    light_direction: tuple[float, float, float] | None = None
    """None keeps RenderParams.light_direction."""
    light_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    """Light colour times intensity: multiplies the rgbaColor of every body."""
    ground_tint: tuple[float, float, float] = (1.0, 1.0, 1.0)
    """Multiplies the whole ground texture (on the GPU, free)."""
    ground_colours: dict[str, tuple[int, int, int]] = field(default_factory=dict)
    """Baked colour name -> RGB it is drawn in this episode (empty: as baked)."""
    texture_noise: np.ndarray | None = None
    """N x N float32 RGB-level offsets over the ground texture's square, or None."""
    object_gain: tuple[tuple[float, float, float], ...] = ()
    """Per map object (the scene's order): per-channel factors on its own colour (none: its own)."""
    camera: CameraParams | None = None
    """This episode's camera (jittered), None for the env's."""
    distractors: tuple[Distractor | None, ...] = ()
    """Per body of the distractor pool: where it stands, None to keep it parked."""

    @property
    def changes_ground_pixels(self) -> bool:
        return bool(self.ground_colours) or self.texture_noise is not None


def palette_lut(colours: dict[str, tuple[int, int, int]]) -> np.ndarray:
    """(2^b)^3 x 3 float32 ratios: a rendered colour is multiplied by its cell's ratio."""
    n = 1 << LUT_BITS
    step = 256 // n
    axis = (np.arange(n, dtype=np.float32) + 0.5) * step
    cells = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    names = list(BAKED_PALETTE)
    baked = np.array([BAKED_PALETTE[k] for k in names], np.float32)
    drawn = np.array([colours.get(k, BAKED_PALETTE[k]) for k in names], np.float32)
    ratio = drawn / np.maximum(baked, 1.0)
    d2 = ((cells[:, None, :] - baked[None]) ** 2).sum(-1)
    w = np.exp(-(d2 - d2.min(1, keepdims=True)) / (2 * PALETTE_SIGMA**2))
    w /= w.sum(1, keepdims=True)
    return (w @ ratio).reshape(n, n, n, 3).astype(np.float32)


def ground_homography(view: list[float], proj: list[float], width: int, height: int,
                      x0: float, y0: float, extent: float, cells: int) -> np.ndarray:
    """3 x 3 map from noise-grid cells (column, row; row 0 north) to image pixels, for cv2.warpPerspective."""
    pv = np.array(proj, np.float64).reshape(4, 4).T @ np.array(view, np.float64).reshape(4, 4).T
    world_to_clip = pv[[0, 1, 3]][:, [0, 1, 3]]  # on the floor z = 0
    ndc_to_px = np.array([[width / 2, 0, width / 2 - 0.5], [0, -height / 2, height / 2 - 0.5], [0, 0, 1]])
    s = extent / cells
    grid_to_world = np.array([[s, 0, x0 + s / 2], [0, -s, y0 + extent - s / 2], [0, 0, 1]])
    return ndc_to_px @ world_to_clip @ grid_to_world


def recolour_ground(img: np.ndarray, ground: np.ndarray, lut: np.ndarray | None,
                    noise: np.ndarray | None, homography: np.ndarray | None) -> None:
    """In place: the ground pixels (mask `ground`) recoloured by `lut`, plus the warped noise."""
    if not ground.any():
        return
    px = img[ground].astype(np.float32)
    if lut is not None:
        q = img[ground] >> (8 - LUT_BITS)
        px *= lut[q[:, 0], q[:, 1], q[:, 2]]
    if noise is not None:
        field_ = cv2.warpPerspective(noise, homography, (img.shape[1], img.shape[0]),
                                     flags=cv2.INTER_LINEAR,
                                     borderMode=cv2.BORDER_REPLICATE)
        px += field_[ground][:, None]
    img[ground] = np.clip(px, 0, 255).astype(np.uint8)
