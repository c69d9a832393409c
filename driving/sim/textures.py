"""Ground textures, painted with OpenCV: one per tile kind and orientation, shared by every map.

A map's ground is drawn from a fixed set of small textures (driving/sim/ground.py
lays them out), never one texture per map: pybullet's EGL plugin frees no texture
and cannot update one in place (changeTexture reaches only its GUI renderer), so a
texture per map is memory kept for the life of the process. Markings follow real
Duckietown tiles (58.5 cm): a solid white line near each outer road edge
(about 4.8 cm), a dashed yellow centre line (about 2.4 cm), red stop lines
across the incoming lane at intersections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache, cached_property

import cv2
import numpy as np

from driving.files import available_memory
from driving.world.lanes import EDGE_NORMAL, INTERSECTIONS, OPENINGS
from driving.world.map import Map, MapError, Tile

# RGB colours.
ASPHALT = (48, 48, 52)
GRASS = (62, 122, 52)
FLOOR = (136, 116, 92)
EMPTY = (20, 20, 20)
WHITE = (235, 235, 235)
YELLOW = (240, 190, 20)
RED = (200, 30, 30)

WHITE_WIDTH = 0.08  # tile units
WHITE_CENTER = 0.5 - 0.02 - WHITE_WIDTH / 2  # lateral offset of the white line centre
YELLOW_WIDTH = 0.04
DASH = 0.1
STOP_WIDTH = 0.06
STOP_DEPTH = 0.06

GL_MAX_TEXTURE_SIZE = 16384
"""Texels per side of the largest ground square a map may have (its composed image): OpenGL
4.x's guaranteed minimum of GL_MAX_TEXTURE_SIZE and Mesa llvmpipe's actual limit, so that any
map's ground can still be uploaded as one texture; both backends accept the same maps."""
PEAK_BYTES_PER_TEXEL = 24
"""Bytes per texel of a map's ground square the memory check allows for: its composed RGB
image (the top-down view) and the copies a video writer makes of it, with room to spare."""
MARGIN_TILES = 2
NOISE_ROWS = 1024  # rows of a baked texture given their grain at a time (bounds the float32 copy)
GROUND_STYLES = ("tiles", "baked")
"""How a map's ground is textured. tiles: from one small texture per tile kind and orientation,
shared by every map, so memory stays flat however many maps a process draws. baked: the whole
map as one texture with its own grain (the look of runs recorded before tiles, bit for bit); the
EGL plugin keeps each such texture for the life of the process, so memory grows with every
distinct map (about 16 bytes a texel)."""
GRAIN_SEED = 0
"""Seed of the ground's grain: one field, periodic over a tile, shared by every tile kind."""
GRAIN_STD = 5.0
"""Grain amplitude (RGB levels), at a quarter of the texture's resolution."""


@dataclass(frozen=True)
class GroundTexture:
    """Where a map's ground square stands, and (on first use) its pixels as one image.

    The camera draws the ground as tile pieces that share one texture per tile kind
    (driving/sim/ground.py); `image` is the same pixels laid out as one square,
    for the top-down view, composed only when something reads it.
    """

    map: Map = field(repr=False, compare=False)
    px_per_tile: int
    x0: float  # world x of the square's west edge
    y0: float  # world y of the square's south edge
    extent: float  # L: the square covers [x0, x0 + L] x [y0, y0 + L]
    side: int  # texels per side of `image`
    margin_tiles: int = MARGIN_TILES
    style: str = "tiles"
    """tiles: the tile kinds' shared textures; baked: the whole map painted as one (GROUND_STYLES)."""

    @property
    def px_per_m(self) -> float:
        return self.side / self.extent

    @cached_property
    def image(self) -> np.ndarray:
        """S x S x 3 uint8 RGB; row 0 is the north edge (y = y0 + L)."""
        return compose_ground(self) if self.style == "tiles" else bake_ground_image(self)

    def world_to_px(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=np.float64)
        col = (xy[..., 0] - self.x0) / self.extent * self.side
        row = (1.0 - (xy[..., 1] - self.y0) / self.extent) * self.side
        return np.stack([col, row], axis=-1)


def _centre_line(a: str, b: str, n: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """Road centre line (tile units, canonical frame) from edge a to edge b: points, unit tangents."""
    na, nb = np.array(EDGE_NORMAL[a]), np.array(EDGE_NORMAL[b])
    h_in, h_out = -na, nb
    t = np.linspace(0.0, 1.0, n)
    turn = h_in[0] * h_out[1] - h_in[1] * h_out[0]
    if abs(turn) < 1e-9:
        p0, p1 = 0.5 * na, 0.5 * nb
        pts = p0 + t[:, None] * (p1 - p0)
        tan = np.repeat(h_in[None], n, axis=0)
        return pts, tan
    corner = 0.5 * na + 0.5 * nb  # the corner the road turns around
    start = 0.5 * na - corner
    a0 = math.atan2(start[1], start[0])
    sweep = math.pi / 2 * (1 if turn > 0 else -1)
    ang = a0 + t * sweep
    pts = corner + 0.5 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    tan = np.sign(sweep) * np.stack([-np.sin(ang), np.cos(ang)], axis=1)
    return pts, tan


class _Painter:
    def __init__(self, tex: np.ndarray, gt: GroundTexture, m: Map, tile: Tile):
        self.tex, self.gt, self.m = tex, gt, m
        c, s = math.cos(tile.angle), math.sin(tile.angle)
        self.rot = np.array([[c, -s], [s, c]])
        self.centre = np.array(m.tile_center(tile.i, tile.j))
        self.scale = gt.px_per_m * m.tile_size  # px per tile unit

    def px(self, uv: np.ndarray) -> np.ndarray:
        world = self.centre + (np.asarray(uv) @ self.rot.T) * self.m.tile_size
        return np.round(self.gt.world_to_px(world) * 16).astype(np.int32)  # 4 fractional bits

    def polyline(self, uv: np.ndarray, colour, width: float) -> None:
        thick = max(1, int(round(width * self.scale)))
        cv2.polylines(self.tex, [self.px(uv)], False, colour, thick, cv2.LINE_AA, shift=4)

    def polygon(self, uv: np.ndarray, colour) -> None:
        cv2.fillPoly(self.tex, [self.px(uv)], colour, cv2.LINE_AA, shift=4)


def _paint_road(p: _Painter, a: str, b: str) -> None:
    pts, tan = _centre_line(a, b)
    left = np.stack([-tan[:, 1], tan[:, 0]], axis=1)
    for side in (-1.0, 1.0):
        p.polyline(pts + side * WHITE_CENTER * left, WHITE, WHITE_WIDTH)
    # Yellow dashes: split the centre line by arc length.
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    k = 0
    start = DASH / 2
    while start < s[-1]:
        end = min(start + DASH, s[-1])
        sel = (s >= start) & (s <= end)
        if sel.sum() >= 2:
            p.polyline(pts[sel], YELLOW, YELLOW_WIDTH)
        start += 2 * DASH
        k += 1


def _paint_intersection(p: _Painter, kind: str) -> None:
    openings = OPENINGS[kind]
    for edge in ("N", "E", "S", "W"):
        n = np.array(EDGE_NORMAL[edge])
        along = np.array([-n[1], n[0]])  # edge direction, counter-clockwise
        if edge not in openings:
            line = np.stack([WHITE_CENTER * n - 0.5 * along, WHITE_CENTER * n + 0.5 * along])
            p.polyline(line, WHITE, WHITE_WIDTH)
            continue
        # Incoming lane: entering through this edge heading -n; its right side
        # is +along... (right of heading h = (h_y, -h_x)).
        h = -n
        right = np.array([h[1], -h[0]])
        d0 = 0.5 - STOP_DEPTH
        quad = np.stack([
            d0 * n, d0 * n + 0.46 * right,
            (d0 - STOP_WIDTH) * n + 0.46 * right, (d0 - STOP_WIDTH) * n,
        ])
        p.polygon(quad, RED)
        # White corner stubs continue the neighbours' edge lines a little.
        for side in (-1.0, 1.0):
            stub = np.stack([0.5 * n + side * WHITE_CENTER * along,
                             (0.5 - 0.12) * n + side * WHITE_CENTER * along])
            p.polyline(stub, WHITE, WHITE_WIDTH)


def texture_side(m: Map, px_per_tile: int, margin_tiles: int = MARGIN_TILES) -> int:
    """Texels per side of the map's square ground texture."""
    return (max(m.width, m.height) + 2 * margin_tiles) * px_per_tile


def check_ground_texture(m: Map, px_per_tile: int, margin_tiles: int = MARGIN_TILES,
                         available: int | None = None) -> None:
    """MapError, naming the map and the limit, when its ground texture cannot be drawn or held.

    An error rather than a quietly lowered resolution: px_per_tile changes what the
    camera sees, and train and eval must see the same thing; the message says which
    render.px_per_tile fits.
    """
    side_tiles = max(m.width, m.height) + 2 * margin_tiles
    size = side_tiles * px_per_tile
    if size > GL_MAX_TEXTURE_SIZE:
        raise MapError(
            f"{m.path}: map {m.name!r} needs a {size} x {size} ground texture ({side_tiles} tiles "
            f"with margins x render.px_per_tile={px_per_tile}), over the GL limit of "
            f"{GL_MAX_TEXTURE_SIZE} texels; set render.px_per_tile <= {GL_MAX_TEXTURE_SIZE // side_tiles}")
    need = size * size * PEAK_BYTES_PER_TEXEL
    available = available_memory() if available is None else available
    if available is not None and need > available:
        fits = int(px_per_tile * math.sqrt(available / need))
        raise MapError(
            f"{m.path}: map {m.name!r} needs about {need / 2**30:.1f} GiB to bake and load its "
            f"{size} x {size} ground texture, and {available / 2**30:.1f} GiB are available; "
            f"set render.px_per_tile <= {max(fits, 1)}")


def ground_texture(m: Map, px_per_tile: int = 160, margin_tiles: int = MARGIN_TILES,
                   style: str = "tiles") -> GroundTexture:
    """The map's ground square: the map with `margin_tiles` of floor around it (pixels on demand)."""
    if style not in GROUND_STYLES:
        raise ValueError(f"render.ground: {style!r} is not one of {GROUND_STYLES}")
    side_tiles = max(m.width, m.height) + 2 * margin_tiles
    return GroundTexture(m, px_per_tile, -margin_tiles * m.tile_size, -margin_tiles * m.tile_size,
                         side_tiles * m.tile_size, side_tiles * px_per_tile, margin_tiles, style)


def bake_ground_image(gt: GroundTexture, seed: int = 0) -> np.ndarray:
    """The whole map painted as one texture, its grain drawn over the whole square (so no two
    maps share a texel: memory per map in the EGL plugin, see GROUND_STYLES)."""
    m, size = gt.map, gt.side
    tex = np.empty((size, size, 3), np.uint8)
    tex[:] = FLOOR
    colours = {"asphalt": ASPHALT, "grass": GRASS, "floor": FLOOR, "empty": EMPTY,
               "calibration_tile": (200, 200, 200)}
    for row in m.tiles:
        for tile in row:
            colour = ASPHALT if tile.drivable else colours[tile.kind]
            ts = m.tile_size
            x, y = tile.i * ts, (m.height - 1 - tile.j) * ts
            c0, r0 = gt.world_to_px(np.array([x, y + ts]))
            c1, r1 = gt.world_to_px(np.array([x + ts, y]))
            tex[int(round(r0)):int(round(r1)), int(round(c0)):int(round(c1))] = colour
    rng = np.random.default_rng(seed)
    noise = rng.normal(0.0, GRAIN_STD, (size // 4, size // 4)).astype(np.float32)
    noise = cv2.resize(noise, (size, size), interpolation=cv2.INTER_LINEAR)
    for r in range(0, size, NOISE_ROWS):  # in slabs: a whole float32 copy is 12 bytes a texel
        slab = tex[r:r + NOISE_ROWS].astype(np.float32) + noise[r:r + NOISE_ROWS, :, None]
        tex[r:r + NOISE_ROWS] = np.clip(slab, 0, 255).astype(np.uint8)
    del noise
    for tile in m.drivable_tiles():
        p = _Painter(tex, gt, m, tile)
        if tile.kind in INTERSECTIONS:
            _paint_intersection(p, tile.kind)
        else:
            a, b = OPENINGS[tile.kind]
            _paint_road(p, a, b)
    return tex


def tile_look(tile: Tile) -> tuple[str, str]:
    """(kind, orientation) of the texture a tile is drawn with; kinds without markings look the
    same in every orientation ("-")."""
    return (tile.kind, tile.orientation) if tile.drivable else (tile.kind, "-")


def _periodic_upsample(low: np.ndarray, size: int) -> np.ndarray:
    """Bilinear upsampling of a square field to size x size that wraps at its edges (tiles meet
    without a seam in the grain)."""
    n = low.shape[0]
    src = (np.arange(size) + 0.5) * n / size - 0.5
    i0 = np.floor(src).astype(np.int64)
    w = (src - i0).astype(np.float32)
    a, b = i0 % n, (i0 + 1) % n
    rows = low[a] * (1 - w)[:, None] + low[b] * w[:, None]
    return rows[:, a] * (1 - w)[None] + rows[:, b] * w[None]


@cache
def _grain(px_per_tile: int) -> np.ndarray:
    """px x px float32 grain shared by every tile, so that surfaces are not flat colour (features
    for the encoder, optical flow for the robot). Seeded: every map looks the same way."""
    rng = np.random.default_rng(GRAIN_SEED)
    low = rng.normal(0.0, GRAIN_STD, (max(1, px_per_tile // 4),) * 2).astype(np.float32)
    return _periodic_upsample(low, px_per_tile)


@cache
def tile_texture(kind: str, orientation: str, px_per_tile: int) -> np.ndarray:
    """One tile's texture, px x px x 3 uint8 RGB, row 0 north: its colour, the grain, its markings.
    Read-only (cached: one copy per process)."""
    tile = Tile(0, 0, kind, orientation if orientation != "-" else "E")
    colours = {"asphalt": ASPHALT, "grass": GRASS, "floor": FLOOR, "empty": EMPTY,
               "calibration_tile": (200, 200, 200)}
    tex = np.empty((px_per_tile, px_per_tile, 3), np.uint8)
    tex[:] = ASPHALT if tile.drivable else colours[tile.kind]
    tex[:] = np.clip(tex.astype(np.float32) + _grain(px_per_tile)[..., None], 0, 255).astype(np.uint8)
    if tile.drivable:
        one = Map(kind, 1.0, [[tile]])
        p = _Painter(tex, ground_texture(one, px_per_tile, 0), one, tile)
        if tile.kind in INTERSECTIONS:
            _paint_intersection(p, tile.kind)
        else:
            a, b = OPENINGS[tile.kind]
            _paint_road(p, a, b)
    tex.flags.writeable = False
    return tex


def compose_ground(gt: GroundTexture) -> np.ndarray:
    """The ground square as one image: the tiles' textures where the map is, floor around it."""
    m, px = gt.map, gt.px_per_tile
    n = gt.side // px
    image = np.tile(tile_texture("floor", "-", px), (n, n, 1))
    top = n - gt.margin_tiles - m.height  # tile rows of floor north of the map
    for row in m.tiles:
        for tile in row:
            r, c = (top + tile.j) * px, (gt.margin_tiles + tile.i) * px
            image[r:r + px, c:c + px] = tile_texture(*tile_look(tile), px)
    return image
