"""Domain randomisation of the lane world (env.kwargs.randomize): ranges, draws, image post-process.

Every draw comes from the env's seeded `np_random`, in a fixed order, at reset
(the scene's look, the camera, distractors, the image knobs) and at each step
(pixel noise), so a seed still gives one rollout. A knob whose range is null
draws nothing; with `enabled: false` (the default) nothing is drawn and the env
renders the frames it rendered before randomisation existed.

What each knob changes on screen, and what pybullet ignores, is written in
driving/sim/appearance.py. The held-out appearance set (ranges outside these)
lives beside the training ranges in conf/env/lane_following.yaml.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

from driving.sim.appearance import BAKED_PALETTE, Appearance, Distractor
from driving.sim.camera import CameraParams
from driving.world.map import Map

Range = tuple[float, float] | None


@dataclass(frozen=True)
class RandomizeParams:
    enabled: bool = False
    """Master switch; false: no draw at all, the frames of an unrandomised env."""
    light_azimuth_deg: Range = (0.0, 360.0)
    """Light direction: azimuth around z, degrees (per episode)."""
    light_elevation_deg: Range = (35.0, 90.0)
    """Light direction: elevation above the floor, degrees (per episode)."""
    light_intensity: Range = (0.75, 1.0)
    """Multiplies every body's colour (pybullet ignores its own light intensity; see appearance.py;
    above 1 clips like ground_tint)."""
    light_colour: Range = (0.9, 1.0)
    """Per-channel factor of the light's colour (white balance)."""
    ground_tint: Range = (0.85, 1.0)
    """Per-channel factor on the whole ground texture (GPU-side; above 1 clips to 1, as a GPU
    colour is at most 1: brighten with exposure)."""
    ground_colour_jitter: Range = (-20.0, 20.0)
    """Per-channel RGB-level offset of each baked ground colour (asphalt, grass, floor, white,
    yellow, red); needs the segmentation mask, about +2 ms a render."""
    texture_noise_std: Range = (0.0, 8.0)
    """RGB levels of world-anchored ground noise (std drawn per episode)."""
    texture_noise_cells_per_tile: int = 8
    """Resolution of the noise field."""
    object_colour: Range = (0.7, 1.3)
    """Per-channel factor on each map object's colour (EGL honours it; TinyRenderer does not)."""
    camera_height: Range = (-0.01, 0.01)
    """Metres added to camera.height."""
    camera_tilt_deg: Range = (-3.0, 3.0)
    camera_fov_deg: Range = (-4.0, 4.0)
    """Degrees added to camera.fov_y_deg (pinhole lens only; a distorting lens has its own K)."""
    camera_forward: Range = (-0.01, 0.01)
    camera_lateral: Range = (-0.01, 0.01)
    exposure: Range = (0.8, 1.25)
    """Image gain (per episode)."""
    blur_sigma: Range = (0.0, 0.8)
    """Gaussian blur, pixels at the observation size (per episode; < 0.3 means none)."""
    noise_std: Range = (0.0, 5.0)
    """Std of the per-step pixel noise, RGB levels (the std is drawn per episode)."""
    distractors: int = 0
    """Bodies kept beside the road (duckies, cones, blocks, trees); 0: none. Built once."""
    distractor_clearance: float = 0.15
    """Metres a distractor keeps from any drivable tile."""


def _u(rng: np.random.Generator, r: Range, size: int | None = None):
    return rng.uniform(r[0], r[1], size) if r is not None else None


def draw_appearance(p: RandomizeParams, rng: np.random.Generator, m: Map, camera: CameraParams,
                    n_objects: int) -> Appearance:
    """One episode's look, every number from `rng` in a fixed order."""
    direction = None
    if p.light_azimuth_deg is not None and p.light_elevation_deg is not None:
        az, el = math.radians(_u(rng, p.light_azimuth_deg)), math.radians(_u(rng, p.light_elevation_deg))
        direction = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
    light = np.ones(3)
    if p.light_intensity is not None:
        light *= _u(rng, p.light_intensity)
    if p.light_colour is not None:
        light *= _u(rng, p.light_colour, 3)
    tint = tuple(_u(rng, p.ground_tint, 3)) if p.ground_tint is not None else (1.0, 1.0, 1.0)
    colours = {}
    if p.ground_colour_jitter is not None:
        for name, rgb in BAKED_PALETTE.items():
            colours[name] = tuple(np.clip(np.array(rgb) + _u(rng, p.ground_colour_jitter, 3), 0, 255))
    noise = None
    if p.texture_noise_std is not None:
        std = _u(rng, p.texture_noise_std)
        cells = max(2, int(round(p.texture_noise_cells_per_tile * (max(m.width, m.height) + 4))))
        noise = (rng.standard_normal((cells, cells), dtype=np.float32) * std).astype(np.float32)
    objects = ()
    if p.object_colour is not None:
        objects = tuple(tuple(_u(rng, p.object_colour, 3)) for _ in range(n_objects))
    return Appearance(light_direction=direction, light_rgb=tuple(light), ground_tint=tint,
                      ground_colours=colours, texture_noise=noise, object_gain=objects,
                      camera=_jittered_camera(p, rng, camera),
                      distractors=_placed_distractors(p, rng, m))


def _jittered_camera(p: RandomizeParams, rng: np.random.Generator, cam: CameraParams) -> CameraParams:
    offsets = {}
    for field_, knob in (("height", p.camera_height), ("tilt_deg", p.camera_tilt_deg),
                         ("fov_y_deg", p.camera_fov_deg), ("forward", p.camera_forward),
                         ("lateral", p.camera_lateral)):
        if knob is not None:
            offsets[field_] = getattr(cam, field_) + float(_u(rng, knob))
    return replace(cam, **offsets)


def _placed_distractors(p: RandomizeParams, rng: np.random.Generator, m: Map) -> tuple:
    """Up to p.distractors poses on non-drivable ground (a pool body stays parked if none is found)."""
    if p.distractors <= 0:
        return ()
    w, h = m.extent
    c = p.distractor_clearance
    ring = [(c * math.cos(a), c * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)]
    out = []
    for _ in range(p.distractors):
        placed = None
        for _ in range(30):
            x, y = rng.uniform(-0.5, w + 0.5), rng.uniform(-0.5, h + 0.5)
            heading = rng.uniform(-math.pi, math.pi)
            if not any(_drivable(m, x + dx, y + dy) for dx, dy in [(0.0, 0.0), *ring]):
                rgba = (*rng.uniform(0.2, 1.0, 3), 1.0)
                placed = Distractor(float(x), float(y), float(heading), tuple(float(v) for v in rgba))
                break
        out.append(placed)
    return tuple(out)


def _drivable(m: Map, x: float, y: float) -> bool:
    key = m.tile_at(x, y)
    return key is not None and m.tiles[key[1]][key[0]].drivable


@dataclass(frozen=True)
class ImageKnobs:
    """One episode's post-process of the camera image: gain, blur, per-step noise."""

    exposure: float = 1.0
    blur_sigma: float = 0.0
    noise_std: float = 0.0

    @classmethod
    def draw(cls, p: RandomizeParams, rng: np.random.Generator) -> ImageKnobs:
        return cls(*(float(_u(rng, r)) if r is not None else d
                     for r, d in ((p.exposure, 1.0), (p.blur_sigma, 0.0), (p.noise_std, 0.0))))

    def apply(self, img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The observed image; the noise is drawn from `rng` every call (every step)."""
        out = img.astype(np.float32)
        if self.blur_sigma >= 0.3:
            out = cv2.GaussianBlur(out, (0, 0), self.blur_sigma)
        if self.exposure != 1.0:
            out *= self.exposure
        if self.noise_std > 0:
            out += rng.standard_normal(out.shape, dtype=np.float32) * self.noise_std
        return np.clip(out, 0, 255).astype(np.uint8)
