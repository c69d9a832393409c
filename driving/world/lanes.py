"""Lane centres per tile (cubic Bezier curves) and the robot's lane pose.

Every drivable tile holds directed *paths*: right-lane centre lines from one of
its open edges to another, for both driving directions (straight and curve
tiles have two, 3-way tiles six, 4-way tiles twelve: every turning path through
the intersection). As in gym-duckietown, a lane centre runs 0.2 tile_size to the
right of the road's centre line, so the two lane centres are 0.4 tile_size apart
(`lane_width`). A left turn's right lane is a quarter circle of radius 0.7 tile
about the tile corner it turns around, a right turn's 0.3 tile; quarter circles
are drawn as cubic Beziers with the usual k = 4/3 (sqrt 2 - 1) handles (radius
error under 0.03 %).

Canonical geometry is written for orientation "N" (enter heading north through
the south edge) in tile units centred on the tile, then rotated by the tile's
orientation (see map.py for the world frame).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from driving.world.map import DRIVABLE_KINDS, Map, MapError, Tile

LANE_OFFSET = 0.2  # tile units from the road centre line to a lane centre
RIGHT_ROAD_EDGE = 0.3  # tile units from the right-lane centre to the road's right edge
LEFT_ROAD_EDGE = 0.7  # ... and to its left edge (beyond the opposite lane)
BEZIER_K = 4.0 / 3.0 * (math.sqrt(2.0) - 1.0)
SAMPLES = 33  # points per path polyline

EDGE_NORMAL = {"N": (0.0, 1.0), "E": (1.0, 0.0), "S": (0.0, -1.0), "W": (-1.0, 0.0)}
OPENINGS = {
    "straight": ("S", "N"),
    "curve_left": ("S", "W"),
    "curve_right": ("S", "E"),
    "3way_left": ("S", "N", "W"),  # branch on the left when entering heading N
    "3way_right": ("S", "N", "E"),  # branch on the right
    "4way": ("S", "N", "E", "W"),
}
INTERSECTIONS = ("3way_left", "3way_right", "4way")


@dataclass(frozen=True)
class LanePose:
    """Where the robot is relative to the right-lane centre of its tile."""

    dist: float
    """Signed metres from the right-lane centre, + to the left."""
    dot_dir: float
    """cos of the angle between the heading and the lane tangent."""
    angle: float
    """Heading minus lane tangent direction, radians in (-pi, pi]."""
    tile: tuple[int, int]
    """(i, j) of the tile."""
    tangent: tuple[float, float]
    """Unit lane direction at the closest point."""
    point: tuple[float, float]
    """Closest point on the lane centre."""
    path: int
    """Index of the path within the tile."""
    on_road: bool
    """False when the point lies outside the road surface (grass corner of a curve)."""
    curvature: float = 0.0
    """Signed curvature of the lane centre at the closest point, 1/m (+ turning left)."""
    progress: float = 0.0
    """Metres along the lane since reset (filled in by the env)."""


def _right(h: np.ndarray) -> np.ndarray:
    return np.array([h[1], -h[0]])


def canonical_path(entry: str, exit_: str) -> np.ndarray:
    """4 x 2 Bezier control points from edge `entry` to edge `exit_` (tile units)."""
    na, nb = np.array(EDGE_NORMAL[entry]), np.array(EDGE_NORMAL[exit_])
    h_in, h_out = -na, nb
    p0 = 0.5 * na + LANE_OFFSET * _right(h_in)
    p3 = 0.5 * nb + LANE_OFFSET * _right(h_out)
    turn = h_in[0] * h_out[1] - h_in[1] * h_out[0]
    if abs(turn) < 1e-9:
        p1, p2 = p0 + (p3 - p0) / 3.0, p0 + 2.0 * (p3 - p0) / 3.0
    else:
        r = 0.5 + LANE_OFFSET if turn > 0 else 0.5 - LANE_OFFSET
        p1, p2 = p0 + BEZIER_K * r * h_in, p3 - BEZIER_K * r * h_out
    return np.stack([p0, p1, p2, p3])


def tile_paths(tile: Tile, tile_size: float, center: tuple[float, float]) -> np.ndarray:
    """P x 4 x 2 world control points of every directed path through a tile."""
    openings = OPENINGS[tile.kind]
    c, s = math.cos(tile.angle), math.sin(tile.angle)
    rot = np.array([[c, -s], [s, c]])
    out = []
    for a in openings:
        for b in openings:
            if a != b:
                cp = canonical_path(a, b)
                out.append(cp @ rot.T * tile_size + np.asarray(center))
    return np.stack(out)


def bezier(cps: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit tangents of cubic Beziers cps[..., 4, 2] at parameters t."""
    t = t[:, None]
    u = 1.0 - t
    p0, p1, p2, p3 = (cps[..., k, None, :] for k in range(4))
    pts = u**3 * p0 + 3 * u**2 * t * p1 + 3 * u * t**2 * p2 + t**3 * p3
    d = 3 * u**2 * (p1 - p0) + 6 * u * t * (p2 - p1) + 3 * t**2 * (p3 - p2)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return pts, d


class LaneGeometry:
    """Precomputed lane polylines for a whole map; lane_pose is a few numpy ops."""

    def __init__(self, map_: Map, samples: int = SAMPLES):
        if not map_.drivable_tiles():
            kinds = sorted({t.kind for row in map_.tiles for t in row})
            raise MapError(f"{map_.path}: no drivable tile (only {', '.join(kinds)}); lanes need "
                           f"at least one of {', '.join(DRIVABLE_KINDS)}")
        self.map = map_
        self.lane_width = 2 * LANE_OFFSET * map_.tile_size
        ts = np.linspace(0.0, 1.0, samples)
        self.control: dict[tuple[int, int], np.ndarray] = {}
        self.points: dict[tuple[int, int], np.ndarray] = {}
        self.tangents: dict[tuple[int, int], np.ndarray] = {}
        for tile in map_.drivable_tiles():
            key = (tile.i, tile.j)
            cps = tile_paths(tile, map_.tile_size, map_.tile_center(tile.i, tile.j))
            pts, tan = bezier(cps, ts)
            self.control[key], self.points[key], self.tangents[key] = cps, pts, tan
        self.kinds = {(t.i, t.j): t.kind for t in map_.drivable_tiles()}
        # Per-segment signed curvature: turn of the tangent over the segment length.
        self.curvature: dict[tuple[int, int], np.ndarray] = {}
        for key, pts in self.points.items():
            tan = self.tangents[key]
            turn = np.arctan2(tan[:, :-1, 0] * tan[:, 1:, 1] - tan[:, :-1, 1] * tan[:, 1:, 0],
                              np.einsum("psk,psk->ps", tan[:, :-1], tan[:, 1:]))
            self.curvature[key] = turn / np.linalg.norm(np.diff(pts, axis=1), axis=-1)

    def lane_pose(self, xy, heading: float) -> LanePose | None:
        """Lane pose at world point xy for a robot heading `heading`; None off drivable tiles."""
        x, y = float(xy[0]), float(xy[1])
        key = self.map.tile_at(x, y)
        if key is None or key not in self.points:
            return None
        pts, tan = self.points[key], self.tangents[key]
        a, b = pts[:, :-1], pts[:, 1:]
        ab = b - a
        p = np.array([x, y])
        t = np.clip(np.einsum("psk,psk->ps", p - a, ab) / np.einsum("psk,psk->ps", ab, ab), 0.0, 1.0)
        q = a + t[..., None] * ab
        d2 = np.einsum("psk,psk->ps", p - q, p - q)
        seg = np.argmin(d2, axis=1)
        rows = np.arange(len(pts))
        closest = q[rows, seg]
        tt = t[rows, seg][:, None]
        tangent = (1 - tt) * tan[rows, seg] + tt * tan[rows, seg + 1]
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
        hvec = np.array([math.cos(heading), math.sin(heading)])
        dots = tangent @ hvec
        offs = p - closest
        dist = tangent[:, 0] * offs[:, 1] - tangent[:, 1] * offs[:, 0]  # + to the left
        # The path the robot follows: best aligned, then nearest (a robot on
        # the left lane facing the right lane's way is 'on' the right lane).
        score = dots - 0.5 * np.abs(dist) / self.lane_width
        k = int(np.argmax(score))
        tx, ty = float(tangent[k, 0]), float(tangent[k, 1])
        angle = math.atan2(hvec[1] * tx - hvec[0] * ty, hvec[0] * tx + hvec[1] * ty)
        ts = self.map.tile_size
        on_road = True
        if self.kinds[key] not in INTERSECTIONS:
            on_road = -RIGHT_ROAD_EDGE * ts <= float(dist[k]) <= LEFT_ROAD_EDGE * ts
        return LanePose(float(dist[k]), float(np.clip(dots[k], -1.0, 1.0)), angle, key,
                        (tx, ty), (float(closest[k, 0]), float(closest[k, 1])), k, on_road,
                        float(self.curvature[key][k, seg[k]]))

    def pose_and_road(self, xy, heading: float) -> tuple[LanePose | None, bool]:
        """(lane pose for `heading`, whether xy is on the road surface).

        The road test does not depend on the heading; asking with the robot's
        own heading lets the env's step use one lane-pose lookup for both.
        """
        pose = self.lane_pose(xy, heading)
        if pose is None:
            return None, False
        if pose.on_road:
            return pose, True
        # The alignment pick may have chosen the far lane; check the other way too.
        other = self.lane_pose(xy, heading + math.pi)
        return pose, bool(other is not None and other.on_road)

    def on_road(self, xy) -> bool:
        """True on the road surface of a drivable tile (any heading)."""
        return self.pose_and_road(xy, 0.0)[1]

    def right_lane_samples(self, key: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        return self.points[key], self.tangents[key]


_GEOMETRY_CACHE: dict[int, LaneGeometry] = {}


def geometry(map_: Map) -> LaneGeometry:
    """The map's lane geometry, built once per Map object; MapError for a map without road."""
    g = _GEOMETRY_CACHE.get(id(map_))
    if g is None or g.map is not map_:
        g = _GEOMETRY_CACHE[id(map_)] = LaneGeometry(map_)
        # Forget it with the map: a process that loads map after map must not keep them all.
        weakref.finalize(map_, _GEOMETRY_CACHE.pop, id(map_), None)
    return g


def lane_pose(map_: Map, xy, heading: float) -> LanePose | None:
    """Signed distance to the right-lane centre, alignment and tile; None off the drivable area."""
    return geometry(map_).lane_pose(xy, heading)


class DirectionOfTravel:
    """Progress along the lane path that continues a direction of travel fixed at the start,
    whatever way the robot faces.

    The lane pose follows the heading: of a tile's two lanes it takes the one the robot faces,
    so a robot driving circles makes progress along one lane or the other in both halves of
    each circle. Here the lane is looked up with the lane direction of the previous step
    instead, so the two halves cancel, and a U-turn followed by driving the other way counts
    as negative progress. Started off the lane, the direction is that of the first lane
    reached. One lane-pose lookup per step (about 40 us here).
    """

    def __init__(self, geometry: LaneGeometry, xy, heading: float) -> None:
        self.geometry = geometry
        self.ref = self._direction(xy, heading)

    def _direction(self, xy, heading: float) -> float | None:
        lp = self.geometry.lane_pose(xy, heading)
        return None if lp is None else math.atan2(lp.tangent[1], lp.tangent[0])

    def step(self, prev_xy, xy, heading: float) -> float:
        """Metres from prev_xy to xy along the direction of travel (signed)."""
        if self.ref is None:
            self.ref = self._direction(xy, heading)
            return 0.0
        lp = self.geometry.lane_pose(xy, self.ref)
        if lp is None:
            return 0.0
        self.ref = math.atan2(lp.tangent[1], lp.tangent[0])
        return float((xy[0] - prev_xy[0]) * lp.tangent[0] + (xy[1] - prev_xy[1]) * lp.tangent[1])
