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

Validation: every number is checked to be a finite number in range, and every
error is a MapError naming the file and the row/column, object or field. Three
things community maps do, which gym-duckietown accepts, load with one MapWarning
each unless `strict=True` (then they are MapErrors): a decorative object (a
floor tag) off the map is skipped; an object of an unknown kind is kept as a
generic box that collides only where it reaches a drivable tile; a start_tile
off the map or off the road is ignored (starts are drawn at random).

start_pose: gym-duckietown's form [[x, y, z], angle] is metres from the north-west corner of
the start tile (x east, z down the rows, y the height, ignored; angle in radians), as its
simulator's reset reads it: x = i * tile_size + x, z = j * tile_size + z for start_tile
(i, j). With no start_tile on the map, gym-duckietown adds it to a drivable tile drawn at each
reset: the only one where the map has one, otherwise the pose is ignored with a MapWarning
(strict: an error) and starts are drawn at random. duckdrive's own form [x, y, heading_deg]
is world metres. Either must be on the map, and on the road where the map has road.

Limits: a map file is read only if it is a regular file of at most MAX_FILE_BYTES; its YAML
is composed by a loader that stops past MAX_YAML_NODES nodes (an alias counted at each use,
so a few kilobytes of aliases cannot stand for a billion nodes) or MAX_YAML_DEPTH levels of
nesting, before any Python object is built; every YAML error, a bad `!!int`, `!!float` or
`!!timestamp` value among them, is a MapError naming the file and the line. A map name
('loop') is looked up only inside MAPS_DIR; a path (ending in .yaml or .yml) is read as given.
The limits are far above every real map: duckietown-world's largest gd1 map, robotarium2,
is 36 kB with 3,938 YAML nodes, 19 x 10 tiles and 145 objects; the widest, MOOC_modcon,
has 29 columns; none nests deeper than 8 levels.
"""

from __future__ import annotations

import math
import reprlib
import types
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

DRIVABLE_KINDS = ("straight", "curve_left", "curve_right", "3way_left", "3way_right", "4way")
NON_DRIVABLE_KINDS = ("asphalt", "grass", "floor", "empty", "calibration_tile")
ORIENTATIONS = ("N", "E", "S", "W")
# Counter-clockwise rotation of a tile's canonical ("N") geometry.
ORIENTATION_ANGLE = {"N": 0.0, "W": math.pi / 2, "S": math.pi, "E": -math.pi / 2}

# Object kinds we know; others load as generic boxes with a warning (strict: an error).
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
DECORATIVE_KINDS = ("floor_tag", "tag")  # no collision meaning: skipped when off the map

# Sanity bounds. Real maps use tile_size 0.585 and are at most 29 tiles across; the bounds
# stop typos (1e9 m tiles) and keep a hostile file from costing more than a second.
TILE_SIZE_RANGE = (0.05, 10.0)
MAX_FILE_BYTES = 256 << 10
"""Bytes of a map file: 7 times robotarium2 (36 kB); pure-Python YAML scans it in a fraction
of a second however it is written."""
MAX_YAML_NODES = 12_000
"""YAML nodes of a map, each alias counted as the whole node it repeats: 3 times
robotarium2's 3,938, room for a 98 x 98 grid (the largest the default render.px_per_tile
draws) with 2,000 nodes of objects; pure-Python PyYAML composes about 30,000 a second on
2 busy cores, so a file past the limit is refused in under half a second."""
MAX_YAML_DEPTH = 32
"""Levels of YAML nesting: real maps reach 8 (an object's place.relative.~SE2Transform.p);
past about 1,000 PyYAML's recursive composer raises RecursionError."""
MAX_TILES_PER_SIDE = 128
"""Tiles a side: 4 times MOOC_modcon's 29. The sim bakes the grid, with 2 tiles of margin,
into one ground texture of at most 16,384 texels a side (GL's limit), so a 128-tile side
still renders at render.px_per_tile up to 124 (the default 160 fits 98 a side)."""
MAX_OBJECTS = 1000
"""Objects of a map: 7 times robotarium2's 145; each becomes a body in the sim."""
MAX_OBJECT_HEIGHT = 50.0


class MapError(ValueError):
    """A map file that cannot be loaded; the message names the file and the field."""


class MapWarning(UserWarning):
    """Something in a map that gym-duckietown accepts and we load with a change (strict: an error)."""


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
    solid: bool = True
    """False for a generic box of unknown kind that reaches no drivable tile: drawn, never hit."""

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
        return self.solid and self.base_kind not in DECORATIVE_KINDS and self.height > 0

    def corners(self) -> list[tuple[float, float]]:
        """The footprint's four corners (world metres)."""
        c, s = math.cos(self.heading), math.sin(self.heading)
        hl, hw = self.footprint[0] / 2, self.footprint[1] / 2
        return [(self.x + dx * c - dy * s, self.y + dx * s + dy * c)
                for dx, dy in ((hl, hw), (hl, -hw), (-hl, -hw), (-hl, hw))]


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

    def reaches_drivable(self, o: MapObject) -> bool:
        """True when the object's footprint (corners, edge midpoints, centre) touches a drivable tile."""
        box = o.corners()
        pts = box + [((a[0] + b[0]) / 2, (a[1] + b[1]) / 2) for a, b in zip(box, box[1:] + box[:1], strict=True)]
        pts.append((o.x, o.y))
        for x, y in pts:
            key = self.tile_at(x, y)
            if key is not None and self.tiles[key[1]][key[0]].drivable:
                return True
        return False


_REPR = reprlib.Repr()
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = 4
_REPR.maxstring = _REPR.maxother = 40


def _show(value: Any) -> str:
    """A short repr for messages (a fuzzed or broken map may hold a million-element list)."""
    if isinstance(value, int) and value.bit_length() > 128:  # repr refuses past 4,300 digits
        return f"an integer of {value.bit_length()} bits"
    return _REPR.repr(value)


def _number(value: Any, where: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    """A finite number in [lo, hi], or a MapError naming `where` (the file and the field)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MapError(f"{where} must be a number, got {_show(value)}")
    try:
        x = float(value)
    except OverflowError:  # an integer past float's range: YAML reads 400 nines as one
        x = math.inf
    if not math.isfinite(x):
        raise MapError(f"{where} must be finite, got {_show(value)}")
    if not lo <= x <= hi:
        raise MapError(f"{where} must be in [{lo:g}, {hi:g}], got {_show(value)}")
    return x


def _index_pair(value: Any, where: str) -> tuple[int, int]:
    """[i, j] of integers (a tile index), or a MapError."""
    if not (isinstance(value, (list, tuple)) and len(value) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        raise MapError(f"{where} must be [i, j] of integers, got {_show(value)}")
    return int(value[0]), int(value[1])


def _xy(value: Any, where: str, lengths: tuple[int, ...] = (2,)) -> list[float]:
    if not (isinstance(value, (list, tuple)) and len(value) in lengths):
        raise MapError(f"{where} must be [x, y], got {_show(value)}")
    return [_number(v, f"{where}[{k}]") for k, v in enumerate(value)]


def _flag(desc: dict, key: str, default: bool, where: str) -> bool:
    value = desc.get(key, default)
    if not isinstance(value, bool):
        raise MapError(f"{where}: '{key}' must be true or false, got {_show(value)}")
    return value


def _warn_or_raise(strict: bool, message: str) -> None:
    if strict:
        raise MapError(message + " (strict)")
    warnings.warn(message, MapWarning, stacklevel=4)


def _parse_tile(text: Any, where: str) -> tuple[str, str]:
    if not isinstance(text, str):
        raise MapError(f"{where}: tile must be a string like 'straight/N', got {_show(text)}")
    text = text.strip()
    if "/" in text:
        kind, orient = (s.strip() for s in text.split("/", 1))
    else:
        kind, orient = text, "E"
    if kind not in DRIVABLE_KINDS and kind not in NON_DRIVABLE_KINDS:
        raise MapError(f"{where}: unknown tile kind {_show(kind)} (known: "
                       f"{', '.join(DRIVABLE_KINDS + NON_DRIVABLE_KINDS)})")
    if orient not in ORIENTATIONS:
        raise MapError(f"{where}: bad orientation {_show(orient)} in {_show(text)} (use N, E, S or W)")
    return kind, orient


def _se2(node: Any, where: str) -> tuple[float, float, float]:
    """Read {~SE2Transform: {p: [x, y], theta_deg: a}} -> (x, y, radians)."""
    if isinstance(node, dict) and "~SE2Transform" in node:
        node = node["~SE2Transform"]
    if not isinstance(node, dict):
        raise MapError(f"{where}: expected an SE2Transform mapping, got {_show(node)}")
    x, y = _xy(node.get("p", [0.0, 0.0]), f"{where}.p")
    theta = math.radians(_number(node.get("theta_deg", 0.0), f"{where}.theta_deg"))
    if "theta" in node:
        theta = _number(node["theta"], f"{where}.theta")
    return x, y, theta


def _object_pose(desc: dict, h: int, ts: float, where: str) -> tuple[float, float, float]:
    """World (x, y, heading) from any of the four pose forms real maps use."""
    rotate = math.radians(_number(desc.get("rotate", 0.0), f"{where}: 'rotate'"))
    if "pos" in desc:
        pos = _xy(desc["pos"], f"{where}: 'pos' (tile units)", (2, 3))
        # pos counts rows downward like `tiles`; y (world) grows upward.
        return pos[0] * ts, (h - pos[1]) * ts, rotate
    if "pose" in desc:
        return _se2(desc["pose"], where + ".pose")
    if "place" in desc:
        place = desc["place"]
        if not isinstance(place, dict):
            raise MapError(f"{where}: 'place' must be a mapping with tile and relative, got {_show(place)}")
        i, j = _index_pair(place.get("tile"), f"{where}: 'place.tile'")
        dx, dy, th = _se2(place.get("relative", {}), where + ".place.relative")
        # duckietown-world counts tile rows upward from the bottom row.
        return (i + 0.5) * ts + dx, (j + 0.5) * ts + dy, th
    if "attach" in desc:
        att = desc["attach"]
        slot = att.get("slot") if isinstance(att, dict) else None
        if not isinstance(att, dict) or isinstance(slot, bool) or not isinstance(slot, int) \
                or slot not in SLOT_OFFSETS:
            raise MapError(f"{where}: 'attach' needs tile: [i, j] and slot 0..7, got {_show(att)}")
        i, j = _index_pair(att.get("tile"), f"{where}: 'attach.tile'")
        ox, oy = SLOT_OFFSETS[slot]
        # As duckietown-world: (tile index + slot offset) * tile_size, in its
        # upward-row frame (the sign stands near a tile corner).
        return (i + ox) * ts, (j + oy) * ts, rotate
    raise MapError(f"{where}: no pose (give one of pos, pose, place, attach)")


def _parse_tiles(rows: Any, path: str) -> list[list[Tile]]:
    if not isinstance(rows, list) or not rows:
        raise MapError(f"{path}: 'tiles' must be a non-empty list of rows")
    width = len(rows[0]) if isinstance(rows[0], list) else 0
    if max(width, len(rows)) > MAX_TILES_PER_SIDE:  # before a Tile is built
        raise MapError(f"{path}: {width} x {len(rows)} tiles is too large (at most "
                       f"{MAX_TILES_PER_SIDE} a side)")
    tiles: list[list[Tile]] = []
    for j, row in enumerate(rows):
        if not isinstance(row, list) or not row:
            raise MapError(f"{path}: tiles row {j} must be a non-empty list, got {_show(row)}")
        if len(row) != width:
            raise MapError(f"{path}: tiles row {j} has {len(row)} tiles, row 0 has {width} (ragged rows)")
        tiles.append([Tile(i, j, *_parse_tile(text, f"{path}: tiles row {j}, column {i}"))
                      for i, text in enumerate(row)])
    return tiles


def _object_items(node: Any, path: str) -> list[tuple[str, Any]]:
    if node is None:
        return []
    if isinstance(node, (dict, list)) and len(node) > MAX_OBJECTS:
        raise MapError(f"{path}: {len(node)} objects, more than {MAX_OBJECTS}")
    if isinstance(node, dict):
        items = [(str(k), v) for k, v in node.items()]
    elif isinstance(node, list):
        items = [(f"object{k}", v) for k, v in enumerate(node)]
    else:
        raise MapError(f"{path}: 'objects' must be a list or a mapping, got {type(node).__name__}")
    return items


def _parse_object(oname: str, desc: Any, m: Map, strict: bool, unknown_seen: set
                  ) -> MapObject | None:
    """One object, or None for a decorative one off the map (skipped with a warning)."""
    path, ts, (w, h) = m.path, m.tile_size, (m.width, m.height)
    where = f"{path}: object {_show(oname)}"
    if not isinstance(desc, dict):
        raise MapError(f"{where}: must be a mapping, got {_show(desc)}")
    kind = desc.get("kind")
    if not isinstance(kind, str) or not kind:
        raise MapError(f"{where}: 'kind' must be a name like 'duckie', got {_show(kind)}")
    known = kind in OBJECT_KINDS or kind.startswith("sign")
    x, y, heading = _object_pose(desc, h, ts, where)
    if not (-0.5 * ts <= x <= (w + 0.5) * ts and -0.5 * ts <= y <= (h + 0.5) * ts):
        message = (f"{where}: position ({x:.2f}, {y:.2f}) m is off the map "
                   f"({w * ts:.2f} x {h * ts:.2f} m)")
        if kind not in DECORATIVE_KINDS:
            raise MapError(message)
        _warn_or_raise(strict, message + "; skipped (decorative)")
        return None
    if "height" in desc and "scale" in desc:
        raise MapError(f"{where}: give 'height' or 'scale', not both")
    base = "sign" if kind.startswith("sign") else kind
    if "height" in desc:
        height = _number(desc["height"], f"{where}: 'height' (metres)", 0.0, MAX_OBJECT_HEIGHT)
    elif "scale" in desc:
        height = _number(desc["scale"], f"{where}: 'scale'", 0.0, MAX_OBJECT_HEIGHT / MESH_HEIGHT) * MESH_HEIGHT
    else:
        height = DEFAULT_HEIGHT.get(base, 0.1)
    o = MapObject(oname, kind, x, y, heading, height, _flag(desc, "optional", False, where),
                  _flag(desc, "static", True, where))
    if not known:
        if kind not in unknown_seen:
            unknown_seen.add(kind)
            _warn_or_raise(strict, f"{where}: unknown kind {_show(kind)}; drawn as a generic box, "
                                   "colliding only where it reaches a drivable tile")
        o = MapObject(oname, kind, x, y, heading, height, o.optional, o.static,
                      solid=m.reaches_drivable(o))
    return o


def _parse_start_tile(index: tuple[int, int] | None, m: Map, strict: bool) -> tuple[int, int] | None:
    """The start tile where it is on the map and drivable; otherwise None, with a MapWarning."""
    if index is None:
        return None
    tile = m.tile(*index)
    if tile is None or not tile.drivable:
        why = "off the map" if tile is None else f"on a {tile.kind} tile, not a drivable one"
        _warn_or_raise(strict, f"{m.path}: 'start_tile' [{index[0]}, {index[1]}] is {why} "
                               f"({m.width} x {m.height} tiles); ignored, starts are drawn at random")
        return None
    return index


def _pose_tile(start_tile: tuple[int, int] | None, m: Map) -> tuple[int, int] | None:
    """The tile gym-duckietown adds a start_pose to at every reset, where that is one tile:
    start_tile when it is on the map (drivable or not), else the map's only drivable tile."""
    if start_tile is not None and m.tile(*start_tile) is not None:
        return start_tile
    drivable = m.drivable_tiles()
    return (drivable[0].i, drivable[0].j) if len(drivable) == 1 else None


def _parse_start_pose(data: dict, m: Map, start_tile: tuple[int, int] | None, strict: bool
                      ) -> tuple[float, float, float] | None:
    """World (x, y, heading) from gym-duckietown's [[x, y, z], angle], relative to the start
    tile, or from [x, y, heading_deg] in world metres (see the module docstring)."""
    if "start_pose" not in data:
        return None
    sp, where = data["start_pose"], f"{m.path}: 'start_pose'"
    form = "must be [[x, y, z], angle] or [x, y, heading_deg]"
    if not isinstance(sp, (list, tuple)) or len(sp) not in (2, 3):
        raise MapError(f"{where} {form}, got {_show(sp)}")
    if len(sp) == 2:
        if not isinstance(sp[0], (list, tuple)) or len(sp[0]) not in (2, 3):
            raise MapError(f"{where} {form}, got {_show(sp)}")
        xz = [_number(v, f"{where}[0][{k}]") for k, v in enumerate(sp[0])]
        heading = _number(sp[1], f"{where}[1]")
        tile = _pose_tile(start_tile, m)
        if tile is None:
            _warn_or_raise(strict, f"{where} {_show(sp)} is relative to the start tile, and the map "
                                   "has no start_tile on it and more than one drivable tile (gym-duckietown "
                                   "adds it to a drivable tile drawn at each reset); ignored, starts are "
                                   "drawn at random")
            return None
        # gym-duckietown's frame: x east from the west edge, z down the rows from the top edge.
        x = tile[0] * m.tile_size + xz[0]
        y = m.height * m.tile_size - (tile[1] * m.tile_size + xz[-1])
        where += f" (relative to tile [{tile[0]}, {tile[1]}])"
    else:
        x, y = (_number(v, f"{where}[{k}]") for k, v in enumerate(sp[:2]))
        heading = math.radians(_number(sp[2], f"{where}[2]"))
    if m.tile_at(x, y) is None:
        raise MapError(f"{where} ({x:.2f}, {y:.2f}) m is off the map "
                       f"({m.extent[0]:.2f} x {m.extent[1]:.2f} m)")
    if not m.drivable_tiles():  # an arena: a start anywhere on it is a start
        return x, y, heading
    from driving.world.lanes import geometry  # lanes builds on this module

    if not geometry(m).on_road((x, y)):
        raise MapError(f"{where} ({x:.2f}, {y:.2f}) m is off the road (tile {m.tile_at(x, y)}); "
                       "every episode would end at its first step")
    return x, y, heading


MAP_KEYS = frozenset({"tiles", "tile_size", "objects", "start_tile", "start_pose"})
"""The top-level keys of a map file (gym-duckietown's); others are warned about, or with strict
an error."""


def parse_map(data: Any, path: str = "<memory>", name: str | None = None, strict: bool = False) -> Map:
    """Validate a loaded YAML document and build a Map (strict: see the module docstring)."""
    if not isinstance(data, dict):
        raise MapError(f"{path}: the map must be a YAML mapping with 'tiles', got {type(data).__name__}")
    if "tile_size" not in data:
        raise MapError(f"{path}: missing 'tile_size' (metres; 0.585 in most Duckietown maps)")
    ts = _number(data["tile_size"], f"{path}: 'tile_size' (metres)", *TILE_SIZE_RANGE)
    m = Map(name or Path(path).stem, ts, _parse_tiles(data.get("tiles"), path), path=path)
    unknown = sorted(str(k) for k in data if k not in MAP_KEYS)
    if unknown:  # a typo (start_pos:, object:) would load a map without it
        _warn_or_raise(strict, f"{path}: unknown top-level keys {unknown} are ignored "
                               f"(a map reads {sorted(MAP_KEYS)})")
    unknown_seen: set[str] = set()
    for oname, desc in _object_items(data.get("objects"), path):
        o = _parse_object(oname, desc, m, strict, unknown_seen)
        if o is not None:
            m.objects.append(o)
    start_tile = _index_pair(data["start_tile"], f"{path}: 'start_tile'") if "start_tile" in data else None
    m.start_tile = _parse_start_tile(start_tile, m, strict)
    m.start_pose = _parse_start_pose(data, m, start_tile, strict)
    return m


MAPS_DIR = Path(__file__).parent / "maps"


class _MapLoader(yaml.SafeLoader):
    """PyYAML's SafeLoader with the map limits applied while it composes, before any Python
    object is built: an alias adds the node count of all it repeats, so the running count is
    the size of the document as parse_map would walk it."""

    def __init__(self, raw: bytes, path: str) -> None:
        super().__init__(raw)
        self.name = path  # marks in messages name the file
        self.map_file = path
        self.depth = 0
        self.expanded_nodes = 0
        self.subtree_nodes: dict[int, int] = {}  # id(node) -> its nodes, aliases expanded
        self.open_subtrees: list[int] = []  # nodes so far under each node being composed

    def fetch_flow_collection_start(self, token_class: Any) -> None:
        # The scanner looks up to 1,024 characters ahead for a key after each '[' or '{', and
        # checks every open level each time: 1,000 of them cost a second before the composer
        # could see the depth.
        if self.flow_level >= MAX_YAML_DEPTH:
            raise MapError(f"{self.map_file}: line {self.line + 1}: nested deeper than "
                           f"{MAX_YAML_DEPTH} levels (the limit; real maps reach 8)")
        super().fetch_flow_collection_start(token_class)

    def compose_node(self, parent: Any, index: Any) -> yaml.Node:
        event = self.peek_event()
        line = f"{self.map_file}: line {event.start_mark.line + 1}"
        if isinstance(event, yaml.AliasEvent):
            target = self.anchors.get(event.anchor)
            if target is not None and id(target) not in self.subtree_nodes:
                raise MapError(f"{line}: alias *{event.anchor} is inside the node it repeats "
                               "(a map is finite)")
            node = super().compose_node(parent, index)  # an undefined alias: ComposerError
            size = self.subtree_nodes[id(node)]
            self.expanded_nodes += size
        else:
            if self.depth >= MAX_YAML_DEPTH:
                raise MapError(f"{line}: nested deeper than {MAX_YAML_DEPTH} levels (the limit; "
                               "real maps reach 8)")
            self.depth += 1
            self.expanded_nodes += 1
            self.open_subtrees.append(0)
            node = super().compose_node(parent, index)
            size = 1 + self.open_subtrees.pop()
            self.subtree_nodes[id(node)] = size
            self.depth -= 1
        if self.expanded_nodes > MAX_YAML_NODES:
            raise MapError(f"{line}: more than {MAX_YAML_NODES} YAML nodes, aliases counted at each "
                           f"use (the limit; the largest community map has 3,938)")
        if self.open_subtrees:
            self.open_subtrees[-1] += size
        return node


def _readable(construct: Any) -> Any:
    """A SafeLoader constructor whose errors on a bad value (`!!int grass` is a ValueError,
    `!!timestamp grass` an AttributeError, `!!bool grass` a KeyError, `!!float ''` an
    IndexError) are ConstructorErrors pointing at the node."""
    caught = (ValueError, TypeError, AttributeError, LookupError, ArithmeticError)

    def explain(node: yaml.Node, e: Exception) -> yaml.constructor.ConstructorError:
        return yaml.constructor.ConstructorError(
            None, None, f"cannot read {node.tag} {_show(node.value)}: {e}", node.start_mark)

    def finish(data: types.GeneratorType, node: yaml.Node) -> Any:
        try:
            yield from data
        except caught as e:
            raise explain(node, e) from None

    def construct_readably(loader: yaml.SafeLoader, node: yaml.Node) -> Any:
        try:
            data = construct(loader, node)
        except caught as e:
            raise explain(node, e) from None
        return finish(data, node) if isinstance(data, types.GeneratorType) else data

    return construct_readably


for _tag, _construct in yaml.SafeLoader.yaml_constructors.items():
    _MapLoader.add_constructor(_tag, _readable(_construct))


def load_map_yaml(raw: bytes, path: str) -> Any:
    """The YAML document in `raw` (a map file's bytes) within the map limits; every YAML error
    is a MapError naming `path`."""
    if len(raw) > MAX_FILE_BYTES:
        raise MapError(f"{path}: {len(raw)} bytes, over the limit of {MAX_FILE_BYTES} bytes")
    loader = None
    try:
        loader = _MapLoader(raw, path)  # reads the encoding: bytes that are not UTF-8 fail here
        return loader.get_single_data()
    except yaml.YAMLError as e:
        raise MapError(f"{path}: not valid YAML: {e}") from None
    finally:
        if loader is not None:
            loader.dispose()


def map_path(name_or_path: str | Path) -> Path:
    """A shipped map name ('loop'), looked up only in MAPS_DIR, or a path to a .yaml/.yml file."""
    p = Path(name_or_path)
    shipped = MAPS_DIR / f"{name_or_path}.yaml"
    try:
        is_path = p.suffix in (".yaml", ".yml")
        found = p.exists() if is_path else None
        inside = shipped.resolve().is_relative_to(MAPS_DIR.resolve())
    except (OSError, ValueError) as e:  # a NUL byte, a symlink loop
        raise MapError(f"map {str(name_or_path)!r}: not a map name or path: {e}") from None
    if is_path:
        if not found:
            raise MapError(f"{p}: no such map file")
        return p
    if not inside:
        raise MapError(f"map {str(name_or_path)!r}: a map name resolves inside {MAPS_DIR} and this "
                       "one points outside it; give a path to a .yaml file instead")
    if shipped.exists():
        return shipped
    known = ", ".join(available_maps())
    raise MapError(f"map {str(name_or_path)!r}: no such file and no shipped map of that name (shipped: {known})")


def load_map(name_or_path: str | Path, strict: bool = False) -> Map:
    """Load a map by shipped name or path; errors name the file and the field.

    strict: raise on what community maps do and gym-duckietown accepts (see the
    module docstring) instead of loading it with a MapWarning.
    """
    path = map_path(name_or_path)
    try:
        if not path.is_file():
            raise MapError(f"{path}: not a regular file")
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise MapError(f"{path}: {size} bytes, over the limit of {MAX_FILE_BYTES} bytes")
        with path.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)  # the file may have grown since stat
    except OSError as e:
        raise MapError(f"{path}: cannot read: {e}") from None
    return parse_map(load_map_yaml(raw, str(path)), str(path), path.stem, strict=strict)


def available_maps() -> list[str]:
    return sorted(q.stem for q in MAPS_DIR.glob("*.yaml"))
