"""Duckietown map YAML -> Map.

World frame (documented once, here): x grows east along tile columns, y grows
*north*, i.e. upward from the bottom row of `tiles`, z up; headings are radians
counter-clockwise from +x. This is duckietown-world's right-handed frame. The
YAML's `tiles` list and `pos:` object coordinates count rows *downward* from the
top-left tile (0, 0), as gym-duckietown does; they are converted here, once.

Tile (i, j) is column i, row j counted from the top; it covers
x in [i, i + 1] * tile_size and y in [H - 1 - j, H - j] * tile_size.

A tile's orientation (N, E, S, W) is the direction the robot is expected to
drive when it enters the tile on its right lane (gym-duckietown's maps say so in
their header comment).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

DRIVABLE_KINDS = ("straight", "curve_left", "curve_right", "3way_left", "3way_right", "4way")
NON_DRIVABLE_KINDS = ("asphalt", "grass", "floor", "empty", "calibration_tile")
ORIENTATIONS = ("N", "E", "S", "W")
# Counter-clockwise rotation of a tile's canonical ("N") geometry.
ORIENTATION_ANGLE = {"N": 0.0, "W": math.pi / 2, "S": math.pi, "E": -math.pi / 2}

# Object kinds we know; anything else is an error naming the object.
OBJECT_KINDS = (
    "duckie", "cone", "barrier", "duckiebot", "bus", "truck", "house", "tree", "building",
    "trafficlight", "floor_tag", "tag", "wall",
)
# Footprint (length, width) per unit height for kinds without an explicit size:
# the collision box grows with the object's height in the map.
FOOTPRINT_PER_HEIGHT = {
    "duckie": (1.0, 0.9), "cone": (0.7, 0.7), "barrier": (0.5, 2.0), "duckiebot": (1.5, 1.25),
    "bus": (3.0, 1.2), "truck": (2.5, 1.2), "house": (1.5, 1.5), "tree": (0.8, 0.8),
    "building": (1.5, 1.5), "trafficlight": (0.3, 0.3), "sign": (0.3, 0.3),
    "floor_tag": (0.0, 0.0), "tag": (0.0, 0.0), "wall": (0.2, 3.0),
}
# duckietown-world's sign slots: offsets (tile units) from the tile index.
SLOT_OFFSETS = {
    0: (0.09, 0.035), 1: (0.035, 0.09), 2: (-0.035, 0.09), 3: (-0.09, 0.035),
    4: (-0.09, -0.035), 5: (-0.035, -0.09), 6: (0.035, -0.09), 7: (0.09, -0.035),
}
DEFAULT_HEIGHT = {"duckie": 0.06, "cone": 0.08, "barrier": 0.08, "duckiebot": 0.12,
                  "sign": 0.18, "tree": 0.25, "house": 0.5, "bus": 0.18, "truck": 0.2,
                  "building": 0.5, "trafficlight": 0.3, "floor_tag": 0.0, "tag": 0.0,
                  "wall": 0.1}
# Mesh base heights, so that `scale` (gym-duckietown's alternative to height)
# gives a height: height = scale * MESH_HEIGHT.
MESH_HEIGHT = 0.12


class MapError(ValueError):
    """A map file that cannot be loaded; the message names the file and the field."""


@dataclass(frozen=True)
class Tile:
    i: int
    j: int
    kind: str
    orientation: str

    @property
    def drivable(self) -> bool:
        return self.kind in DRIVABLE_KINDS

    @property
    def angle(self) -> float:
        return ORIENTATION_ANGLE[self.orientation]


@dataclass(frozen=True)
class MapObject:
    name: str
    kind: str
    x: float
    y: float
    heading: float
    height: float
    optional: bool = False
    static: bool = True

    @property
    def base_kind(self) -> str:
        return "sign" if self.kind.startswith("sign") else self.kind

    @property
    def footprint(self) -> tuple[float, float]:
        """(length along heading, width) of the collision box, metres."""
        per = FOOTPRINT_PER_HEIGHT.get(self.base_kind, (1.0, 1.0))
        return per[0] * self.height, per[1] * self.height

    @property
    def collidable(self) -> bool:
        return self.base_kind not in ("floor_tag", "tag") and self.height > 0


@dataclass
class Map:
    name: str
    tile_size: float
    tiles: list[list[Tile]]  # tiles[j][i], j = row from the top
    objects: list[MapObject] = field(default_factory=list)
    start_tile: tuple[int, int] | None = None
    start_pose: tuple[float, float, float] | None = None  # x, y, heading (world)
    path: str = "<memory>"

    @property
    def width(self) -> int:
        return len(self.tiles[0])

    @property
    def height(self) -> int:
        return len(self.tiles)

    @property
    def extent(self) -> tuple[float, float]:
        return self.width * self.tile_size, self.height * self.tile_size

    def tile(self, i: int, j: int) -> Tile | None:
        if 0 <= i < self.width and 0 <= j < self.height:
            return self.tiles[j][i]
        return None

    def tile_at(self, x: float, y: float) -> tuple[int, int] | None:
        """(i, j) of the tile under world point (x, y), None off the grid."""
        i = math.floor(x / self.tile_size)
        j = self.height - 1 - math.floor(y / self.tile_size)
        if 0 <= i < self.width and 0 <= j < self.height:
            return i, j
        return None

    def tile_center(self, i: int, j: int) -> tuple[float, float]:
        ts = self.tile_size
        return (i + 0.5) * ts, (self.height - j - 0.5) * ts

    def drivable_tiles(self) -> list[Tile]:
        return [t for row in self.tiles for t in row if t.drivable]


def _parse_tile(text: Any, where: str) -> tuple[str, str]:
    if not isinstance(text, str):
        raise MapError(f"{where}: tile must be a string like 'straight/N', got {text!r}")
    text = text.strip()
    if "/" in text:
        kind, orient = (s.strip() for s in text.split("/", 1))
    else:
        kind, orient = text, "E"
    if kind not in DRIVABLE_KINDS and kind not in NON_DRIVABLE_KINDS:
        raise MapError(f"{where}: unknown tile kind {kind!r} (known: "
                       f"{', '.join(DRIVABLE_KINDS + NON_DRIVABLE_KINDS)})")
    if orient not in ORIENTATIONS:
        raise MapError(f"{where}: bad orientation {orient!r} in {text!r} (use N, E, S or W)")
    return kind, orient


def _se2(node: Any, where: str) -> tuple[float, float, float]:
    """Read {~SE2Transform: {p: [x, y], theta_deg: a}} -> (x, y, radians)."""
    if isinstance(node, dict) and "~SE2Transform" in node:
        node = node["~SE2Transform"]
    if not isinstance(node, dict):
        raise MapError(f"{where}: expected an SE2Transform mapping, got {node!r}")
    p = node.get("p", [0.0, 0.0])
    if not (isinstance(p, (list, tuple)) and len(p) == 2):
        raise MapError(f"{where}: 'p' must be [x, y], got {p!r}")
    theta = math.radians(float(node.get("theta_deg", 0.0)))
    if "theta" in node:
        theta = float(node["theta"])
    return float(p[0]), float(p[1]), theta


def _object_pose(desc: dict, w: int, h: int, ts: float, where: str) -> tuple[float, float, float]:
    """World (x, y, heading) from any of the four pose forms real maps use."""
    rotate = math.radians(float(desc.get("rotate", 0.0)))
    if "pos" in desc:
        pos = desc["pos"]
        if not (isinstance(pos, (list, tuple)) and len(pos) in (2, 3)):
            raise MapError(f"{where}: 'pos' must be [x, y] in tile units, got {pos!r}")
        # pos counts rows downward like `tiles`; y (world) grows upward.
        return float(pos[0]) * ts, (h - float(pos[1])) * ts, rotate
    if "pose" in desc:
        x, y, th = _se2(desc["pose"], where + ".pose")
        return x, y, th
    if "place" in desc:
        place = desc["place"]
        tile = place.get("tile") if isinstance(place, dict) else None
        if not (isinstance(tile, (list, tuple)) and len(tile) == 2):
            raise MapError(f"{where}: 'place.tile' must be [i, j], got {tile!r}")
        dx, dy, th = _se2(place.get("relative", {}), where + ".place.relative")
        # duckietown-world counts tile rows upward from the bottom row.
        cx, cy = (tile[0] + 0.5) * ts, (tile[1] + 0.5) * ts
        return cx + dx, cy + dy, th
    if "attach" in desc:
        att = desc["attach"]
        tile = att.get("tile") if isinstance(att, dict) else None
        slot = att.get("slot") if isinstance(att, dict) else None
        if not (isinstance(tile, (list, tuple)) and len(tile) == 2) or slot not in SLOT_OFFSETS:
            raise MapError(f"{where}: 'attach' needs tile: [i, j] and slot 0..7, got {att!r}")
        ox, oy = SLOT_OFFSETS[int(slot)]
        # As duckietown-world: (tile index + slot offset) * tile_size, in its
        # upward-row frame (the sign stands near a tile corner).
        return (tile[0] + ox) * ts, (tile[1] + oy) * ts, rotate
    raise MapError(f"{where}: no pose (give one of pos, pose, place, attach)")


def parse_map(data: Any, path: str = "<memory>", name: str | None = None) -> Map:
    """Validate a loaded YAML document and build a Map."""
    if not isinstance(data, dict):
        raise MapError(f"{path}: the map must be a YAML mapping with 'tiles', got {type(data).__name__}")
    if "tile_size" not in data:
        raise MapError(f"{path}: missing 'tile_size' (metres; 0.585 in most Duckietown maps)")
    try:
        ts = float(data["tile_size"])
    except (TypeError, ValueError):
        raise MapError(f"{path}: 'tile_size' must be a number, got {data['tile_size']!r}") from None
    if not ts > 0:
        raise MapError(f"{path}: 'tile_size' must be positive, got {ts}")
    rows = data.get("tiles")
    if not isinstance(rows, list) or not rows:
        raise MapError(f"{path}: 'tiles' must be a non-empty list of rows")
    width = None
    tiles: list[list[Tile]] = []
    for j, row in enumerate(rows):
        if not isinstance(row, list):
            raise MapError(f"{path}: tiles row {j} must be a list, got {row!r}")
        if width is None:
            width = len(row)
        elif len(row) != width:
            raise MapError(f"{path}: tiles row {j} has {len(row)} tiles, row 0 has {width} (ragged rows)")
        out = []
        for i, text in enumerate(row):
            kind, orient = _parse_tile(text, f"{path}: tiles row {j}, column {i}")
            out.append(Tile(i, j, kind, orient))
        tiles.append(out)
    assert width is not None
    h = len(tiles)
    objects_node = data.get("objects") or []
    if isinstance(objects_node, dict):
        items = list(objects_node.items())
    elif isinstance(objects_node, list):
        items = [(f"object{k}", v) for k, v in enumerate(objects_node)]
    else:
        raise MapError(f"{path}: 'objects' must be a list or a mapping")
    objects = []
    for oname, desc in items:
        where = f"{path}: object {oname!r}"
        if not isinstance(desc, dict):
            raise MapError(f"{where}: must be a mapping, got {desc!r}")
        kind = desc.get("kind")
        if not isinstance(kind, str) or not (kind in OBJECT_KINDS or kind.startswith("sign")):
            raise MapError(f"{where}: unknown kind {kind!r}")
        x, y, heading = _object_pose(desc, width, h, ts, where)
        if not (-0.5 * ts <= x <= (width + 0.5) * ts and -0.5 * ts <= y <= (h + 0.5) * ts):
            raise MapError(f"{where}: position ({x:.2f}, {y:.2f}) m is off the map "
                           f"({width * ts:.2f} x {h * ts:.2f} m)")
        if "height" in desc and "scale" in desc:
            raise MapError(f"{where}: give 'height' or 'scale', not both")
        base = "sign" if kind.startswith("sign") else kind
        if "height" in desc:
            height = float(desc["height"])
        elif "scale" in desc:
            height = float(desc["scale"]) * MESH_HEIGHT
        else:
            height = DEFAULT_HEIGHT.get(base, 0.1)
        objects.append(MapObject(str(oname), kind, x, y, heading, height,
                                 bool(desc.get("optional", False)), bool(desc.get("static", True))))
    start_tile = None
    if "start_tile" in data:
        st = data["start_tile"]
        if not (isinstance(st, (list, tuple)) and len(st) == 2
                and 0 <= st[0] < width and 0 <= st[1] < h):
            raise MapError(f"{path}: 'start_tile' must be [i, j] on the map, got {st!r}")
        if not tiles[st[1]][st[0]].drivable:
            raise MapError(f"{path}: 'start_tile' {list(st)} is not a drivable tile")
        start_tile = (int(st[0]), int(st[1]))
    start_pose = None
    if "start_pose" in data:
        sp = data["start_pose"]
        # gym-duckietown: [[x, y, z], angle] with x, z in metres (z counting
        # rows downward); also accept [x, y, heading_deg] in world metres.
        try:
            if isinstance(sp[0], (list, tuple)):
                sx, sz = float(sp[0][0]), float(sp[0][2] if len(sp[0]) == 3 else sp[0][1])
                start_pose = (sx, h * ts - sz, float(sp[1]))
            else:
                start_pose = (float(sp[0]), float(sp[1]), math.radians(float(sp[2])))
        except (TypeError, ValueError, IndexError):
            raise MapError(f"{path}: 'start_pose' must be [[x, y, z], angle] or [x, y, heading_deg]") from None
    return Map(name or Path(path).stem, ts, tiles, objects, start_tile, start_pose, path)


MAPS_DIR = Path(__file__).parent / "maps"


def map_path(name_or_path: str | Path) -> Path:
    """A shipped map name ('loop') or a path to a YAML file."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.exists():
        return p
    shipped = MAPS_DIR / f"{name_or_path}.yaml"
    if shipped.exists():
        return shipped
    known = ", ".join(sorted(q.stem for q in MAPS_DIR.glob("*.yaml")))
    raise MapError(f"map {str(name_or_path)!r}: no such file and no shipped map of that name (shipped: {known})")


def load_map(name_or_path: str | Path) -> Map:
    """Load a map by shipped name or path; errors name the file and the field."""
    path = map_path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise MapError(f"{path}: not valid YAML: {e}") from None
    return parse_map(data, str(path), path.stem)


def available_maps() -> list[str]:
    return sorted(q.stem for q in MAPS_DIR.glob("*.yaml"))
