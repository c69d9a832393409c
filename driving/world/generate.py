"""Seeded Duckietown maps: closed loops (optionally with 3-way and 4-way junctions), scenery
off the road, and a train and a test split of seeds that never overlap.

A map is grown, not searched for. The loop encloses a region of non-road tiles (the
*interior*) that starts as one tile and grows a tile at a time; the road is every tile
that touches the interior, by a side or a corner. A growth step is kept only when that
ring is still one simple cycle in which each road tile has exactly two road neighbours,
so two stretches of road never run side by side and every shape comes out of one rule:
straights along the interior's long sides, left and right curves at its convex and
concave corners, S-bends (a left curve beside a right one) where its outline steps.
Junctions are chords: a straight road from one road tile to another with no road beside
it; a chord that crosses a road or meets a 3-way makes a 4-way. A tile's kind and
orientation follow from which of its neighbours are road (the orientation is the loop's
direction of travel), so neighbouring tiles always open onto each other; `validate`
checks that with the lane geometry of driving/world/lanes.py: every lane ends where a
lane of the next tile starts, at the same point and heading, the lanes connect every
drivable tile, and every lane lies on a closed cycle of lanes.

Objects (duckies, cones, trees, houses, signs; junction signs beside junctions) stand on
non-road tiles, one a tile at most, their whole footprint inside the tile.

Splits: `train` seeds 0 .. 999,999 and `test` seeds 1,000,000 .. 1,999,999, and road
shapes too: seeds alone would not hold a map out (among 3,000 train seeds, the road
tile layouts of 64.5 % of 1,000 test seeds' loops appeared already), so each road shape, up to
shifts, quarter turns and mirrors (`layout_key`), belongs to one split by a hash
(`layout_split`, TEST_SHARE of the shapes in test), and a seed redraws its road until the
shape is of its split. `generate_map(seed)` is a pure function of its arguments, so
"test:1000007" names one map everywhere; `MapSpec(split, width, height, ...).draw(rng)`
draws a seed of its split from a numpy Generator and returns the loaded Map (one per env
reset).

Measured by hand on this 2-core CPU beside other jobs (load 4-8), the PD expert
(LaneFollowingController(speed=0.7), state observation, 2 seeded starts a map, episodes of
2.5 loop lengths): on 120 loop maps (train seeds 0-59, test seeds 1,000,000-1,000,059) 240
of 240 episodes lap, none collides or leaves the road, mean |lateral| at most 1.1 cm; on 60
junction maps (the same seeds, intersections=True) none of 120 collides or leaves the road
and all drive over two loop lengths in the lane's direction, while 91 count a lap by
training/metrics.py (the others keep to a sub-loop that misses the start tile). A draw
(generate and load) took 2 ms for a train loop, 7 ms for a test loop (a quarter of the
shapes are test's, so test redraws about four times), 9 and 25 ms with junctions; lanes.py's
geometry of the drawn map 2-5 ms more.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from driving.world.lanes import geometry
from driving.world.map import FOOTPRINT_PER_HEIGHT, Map, MapError, load_map, parse_map

TILE_SIZE = 0.585  # metres, as nearly every Duckietown map
SPLITS = {"train": (0, 1_000_000), "test": (1_000_000, 2_000_000)}
"""split -> [first seed, last seed + 1): disjoint ranges."""
SIZE_RANGE = (5, 9)
"""Tiles a side (inclusive) of a loop map, border included."""
SIZE_RANGE_INTERSECTIONS = (7, 10)
"""... of a map with junctions: a chord needs an interior three tiles across."""
BORDER = 1  # tiles of scenery between the road and the map's edge
MAX_CHORDS = 3
TEST_SHARE = 0.25  # of road shapes (layout_split)
LAYOUT_TRIES = 200  # roads drawn for a seed before its size range is called too small

# Grid directions (di, dj): j counts rows downward, so north is -j.
STEP = {"N": (0, -1), "E": (1, 0), "S": (0, 1), "W": (-1, 0)}
OPPOSITE = {"N": "S", "S": "N", "E": "W", "W": "E"}
LEFT = {"N": "W", "W": "S", "S": "E", "E": "N"}  # the heading after a left turn
RIGHT = {v: k for k, v in LEFT.items()}
COMPASS_DEG = {"E": 0, "N": 90, "W": 180, "S": 270}  # a heading as the map's counter-clockwise `rotate`

# Scenery: (kind, height range in metres, weight). Heights keep footprints inside a tile.
SCENERY = (("tree", (0.18, 0.32), 4), ("house", (0.2, 0.32), 2), ("duckie", (0.05, 0.07), 3),
           ("cone", (0.07, 0.09), 2), ("sign", (0.15, 0.18), 2))
ROADSIDE_SIGNS = ("sign_stop", "sign_yield", "sign_duck_crossing", "sign_pedestrian",
                  "sign_no_left_turn", "sign_no_right_turn", "sign_oneway_right", "sign_do_not_enter")
JUNCTION_SIGNS = {3: ("sign_T_intersect", "sign_left_T_intersect", "sign_right_T_intersect"),
                  4: ("sign_4_way_intersect",)}
SQUARE_ON = ("house",)  # kinds turned by multiples of 90 degrees only
SCENERY_FRACTION = (0.15, 0.4)  # share of non-road tiles that get an object
OBJECT_MARGIN = 0.03  # tile units kept between an object's footprint and its tile's edge

Cell = tuple[int, int]


def split_of(seed: int) -> str:
    """The split a seed belongs to; ValueError outside both."""
    for name, (lo, hi) in SPLITS.items():
        if lo <= seed < hi:
            return name
    raise ValueError(f"seed {seed} is in no split ({_split_ranges()})")


def _split_ranges() -> str:
    return ", ".join(f"{k}: {lo}..{hi - 1}" for k, (lo, hi) in SPLITS.items())


def _neighbours(c: Cell) -> list[tuple[str, Cell]]:
    return [(d, (c[0] + di, c[1] + dj)) for d, (di, dj) in STEP.items()]


def _ring(interior: set[Cell]) -> set[Cell]:
    """Tiles that touch the interior by a side or a corner."""
    return {(i + di, j + dj) for i, j in interior for di in (-1, 0, 1) for dj in (-1, 0, 1)} - interior


def _cycle(road: set[Cell]) -> list[Cell] | None:
    """The road as one cycle in order, or None when it is not one simple cycle of tiles
    each with exactly two road neighbours."""
    for c in road:
        if sum(n in road for _, n in _neighbours(c)) != 2:
            return None
    start = min(road)
    order, prev, cur = [start], None, start
    while True:
        nxt = [n for _, n in _neighbours(cur) if n in road and n != prev]
        if prev is None:
            nxt = nxt[:1]
        prev, cur = cur, nxt[0]
        if cur == start:
            break
        order.append(cur)
    return order if len(order) == len(road) else None


def _grow_interior(rng: np.random.Generator, w: int, h: int) -> tuple[set[Cell], list[Cell]]:
    """A random interior inside the border and its loop (in order)."""
    lo, hi_i, hi_j = BORDER + 1, w - BORDER - 2, h - BORDER - 2
    cells = [(i, j) for i in range(lo, hi_i + 1) for j in range(lo, hi_j + 1)]
    target = max(1, int(math.ceil(len(cells) * rng.uniform(0.4, 1.0))))
    interior = {cells[int(rng.integers(len(cells)))]}
    loop = _cycle(_ring(interior))
    for _ in range(30 * target):
        if len(interior) >= target:
            break
        frontier = sorted({n for c in interior for _, n in _neighbours(c)
                           if n not in interior and lo <= n[0] <= hi_i and lo <= n[1] <= hi_j})
        if not frontier:
            break
        grown = interior | {frontier[int(rng.integers(len(frontier)))]}
        ring = _cycle(_ring(grown))
        if ring is not None:
            interior, loop = grown, ring
    return interior, loop


def _chords(openings: dict[Cell, set[str]], w: int, h: int) -> list[tuple[Cell, str, list[Cell]]]:
    """Every straight chord (start tile, direction, tiles it adds or crosses) from a road tile
    to another, through non-road tiles with no road beside them; it may cross a straight
    road square on (making a 4-way) and go on."""
    found = []
    for u in sorted(openings):
        for d in sorted(STEP):
            if d in openings[u] or len(openings[u]) >= 4:
                continue
            di, dj = STEP[d]
            side = [STEP[LEFT[d]], STEP[RIGHT[d]]]
            path: list[Cell] = []
            c = (u[0] + di, u[1] + dj)
            while BORDER <= c[0] < w - BORDER and BORDER <= c[1] < h - BORDER:
                if c in openings:
                    if path and len(openings[c]) < 4:
                        found.append((u, d, path + [c]))
                    crossable = openings[c] == {LEFT[d], RIGHT[d]}
                    if not (path and crossable):
                        break
                elif any((c[0] + si, c[1] + sj) in openings for si, sj in side):
                    break
                path.append(c)
                c = (c[0] + di, c[1] + dj)
    return found


def _add_chord(openings: dict[Cell, set[str]], u: Cell, d: str, path: list[Cell]) -> None:
    openings[u].add(d)
    for c in path[:-1]:
        openings.setdefault(c, set()).update((d, OPPOSITE[d]))
    openings[path[-1]].add(OPPOSITE[d])


def _makes_4way(openings: dict[Cell, set[str]], u: Cell, d: str, path: list[Cell]) -> bool:
    """Whether a chord starts or ends on a 3-way, or crosses a road."""
    return (len(openings[u]) == 3 or len(openings[path[-1]]) == 3
            or any(c in openings for c in path[:-1]))


def _tile(opens: set[str], heading: str | None, turn_to: str | None) -> str:
    """kind/orientation of a road tile from its open edges; the orientation is the heading of
    the loop's travel through it where it has one (the map format's meaning)."""
    if len(opens) == 4:
        return "4way"
    if len(opens) == 3:
        missing = ({"N", "E", "S", "W"} - opens).pop()
        for o in ([heading] if heading else []) + ["N", "E", "S", "W"]:
            if RIGHT[o] == missing:  # the branch (opposite the missing edge) is on the left
                return f"3way_left/{o}"
            if LEFT[o] == missing:
                return f"3way_right/{o}"
    a, b = sorted(opens)
    if OPPOSITE[a] == b:
        if heading is None or heading not in opens:
            heading = "N" if "N" in opens else "E"
        return f"straight/{heading}"
    if heading is None or turn_to is None:  # curves lie on the loop, which gives both
        raise AssertionError(f"curve with edges {sorted(opens)} has no travel direction")
    return f"curve_left/{heading}" if LEFT[heading] == turn_to else f"curve_right/{heading}"


def _direction(a: Cell, b: Cell) -> str:
    return next(d for d, (di, dj) in STEP.items() if (a[0] + di, a[1] + dj) == b)


def _scenery(rng: np.random.Generator, road: dict[Cell, set[str]], w: int, h: int) -> list[dict]:
    """Objects on non-road tiles, at most one a tile, each footprint inside its tile; signs
    stand at the edge of a tile beside the road, facing it (junction signs by junctions)."""
    free = [(i, j) for j in range(h) for i in range(w) if (i, j) not in road]
    count = int(round(len(free) * rng.uniform(*SCENERY_FRACTION)))
    weights = np.array([s[2] for s in SCENERY], float)
    objects = []
    for k in sorted(int(x) for x in rng.permutation(len(free))[:count]):
        i, j = free[k]
        kind, (h_lo, h_hi), _ = SCENERY[int(rng.choice(len(SCENERY), p=weights / weights.sum()))]
        height = round(float(rng.uniform(h_lo, h_hi)), 3)
        length, width = (f * height / TILE_SIZE for f in FOOTPRINT_PER_HEIGHT[kind])
        if kind in SQUARE_ON:  # walls along the tile's sides: a larger house fits
            rotate = 90 * int(rng.integers(0, 4))
            reach = 0.5 * max(length, width) + OBJECT_MARGIN  # tile units
        else:
            rotate = int(rng.integers(0, 360))
            reach = 0.5 * math.hypot(length, width) + OBJECT_MARGIN  # at any rotation
        x, y = (c + float(rng.uniform(reach, 1.0 - reach)) for c in (i, j))
        road_sides = [(d, n) for d, n in _neighbours((i, j)) if n in road]
        if kind == "sign":
            junctions = [len(road[n]) for _, n in road_sides if len(road[n]) > 2]
            names = JUNCTION_SIGNS[max(junctions)] if junctions else ROADSIDE_SIGNS
            kind = names[int(rng.integers(len(names)))]
            if road_sides:
                d, _ = road_sides[int(rng.integers(len(road_sides)))]
                di, dj = STEP[d]
                along = float(rng.uniform(reach - 0.5, 0.5 - reach))
                x = i + 0.5 + (0.5 - reach) * di + along * abs(dj)
                y = j + 0.5 + (0.5 - reach) * dj + along * abs(di)
                rotate = COMPASS_DEG[d]
        objects.append({"kind": kind, "pos": [round(x, 3), round(y, 3)], "rotate": rotate,
                        "height": height})
    return objects


def _size(rng: np.random.Generator, size, intersections: bool) -> tuple[int, int]:
    """(w, h) from None (the default range), (w, h), or ((w_lo, w_hi), (h_lo, h_hi))."""
    lo_needed = SIZE_RANGE_INTERSECTIONS[0] if intersections else 2 * BORDER + 3
    if size is None:
        size = (SIZE_RANGE_INTERSECTIONS if intersections else SIZE_RANGE,) * 2
    ranges = [tuple(s) if isinstance(s, (tuple, list)) else (s, s) for s in size]
    if len(ranges) != 2 or any(len(r) != 2 or not all(isinstance(v, (int, np.integer)) for v in r)
                               for r in ranges):
        raise ValueError(f"size must be (w, h) or ((w_lo, w_hi), (h_lo, h_hi)) in tiles, got {size!r}")
    for name, (a, b) in zip(("width", "height"), ranges, strict=True):
        if not lo_needed <= a <= b:
            raise ValueError(f"map {name} range {a}..{b}: needs {lo_needed} <= lo <= hi tiles"
                             + (" for intersections" if intersections else ""))
    return tuple(int(rng.integers(a, b + 1)) for a, b in ranges)  # type: ignore[return-value]


def _road(rng: np.random.Generator, w: int, h: int, intersections: bool
          ) -> tuple[dict[Cell, set[str]], list[Cell], set[Cell]] | None:
    """(open edges of each road tile, the loop in order, the interior), or None where
    junctions were asked for and no chord fits this interior."""
    interior, loop = _grow_interior(rng, w, h)
    openings: dict[Cell, set[str]] = {c: set() for c in loop}
    for a, b in zip(loop, loop[1:] + loop[:1], strict=True):
        openings[a].add(_direction(a, b))
        openings[b].add(_direction(b, a))
    if intersections:
        for _ in range(int(rng.integers(1, MAX_CHORDS + 1))):
            found = _chords(openings, w, h)
            if not found:
                break
            # Half the time a chord that makes a 4-way, where one fits: few chords cross by chance.
            four = [c for c in found if _makes_4way(openings, *c)]
            pool = four if four and rng.random() < 0.5 else found
            _add_chord(openings, *pool[int(rng.integers(len(pool)))])
        if all(len(o) == 2 for o in openings.values()):
            return None
    return openings, loop, interior


def layout_key(road) -> str:
    """The road's shape up to translation, rotation and mirroring: two maps with one key drive
    alike (a mirrored loop is the original driven the other way round)."""
    cells = np.array(sorted(road))
    forms = []
    for swap in (False, True):
        for si in (1, -1):
            for sj in (1, -1):
                c = cells[:, ::-1] if swap else cells
                c = c * (si, sj)
                c = c - c.min(axis=0)
                forms.append(";".join(f"{i},{j}" for i, j in sorted(map(tuple, c.tolist()))))
    return min(forms)


def layout_split(road) -> str:
    """The split a road shape belongs to: a hash of layout_key puts TEST_SHARE of the shapes in
    test and the rest in train, so no test map is a shifted, turned or mirrored train map."""
    digest = hashlib.blake2b(layout_key(road).encode(), digest_size=8).digest()
    return "test" if int.from_bytes(digest, "big") / 2.0**64 < TEST_SHARE else "train"


def generate_map(seed: int, size=None, intersections: bool = False, objects: bool = True) -> dict:
    """The map of `seed` as a map-YAML document (the dict map.py's parse_map reads).

    size: None (SIZE_RANGE a side, or SIZE_RANGE_INTERSECTIONS), (w, h) tiles, or
    ((w_lo, w_hi), (h_lo, h_hi)) drawn from the seed. intersections: add one to MAX_CHORDS
    chords (3-way and 4-way junctions). objects: scenery off the road. The road's shape is
    redrawn until it belongs to the seed's split (layout_split).
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    split = split_of(int(seed))
    rng = np.random.default_rng(int(seed))
    for _ in range(LAYOUT_TRIES):
        w, h = _size(rng, size, intersections)
        road = _road(rng, w, h, intersections)
        if road is not None and layout_split(road[0]) == split:
            break
    else:
        raise ValueError(f"seed {seed}: no road of the {split} split in {LAYOUT_TRIES} draws of "
                         f"size {size} (too few shapes fit; widen the size range)")
    openings, loop, interior = road
    if rng.random() < 0.5:  # travel clockwise or counter-clockwise
        loop = loop[::-1]
    travel = {b: (_direction(a, b), _direction(b, c))
              for a, b, c in zip(loop[-1:] + loop[:-1], loop, loop[1:] + loop[:1], strict=True)}
    outside = str(rng.choice(["grass", "floor"]))
    inside = interior - set(openings)  # chords cross the interior
    tiles = [[_tile(openings[(i, j)], *travel.get((i, j), (None, None))) if (i, j) in openings
              else ("grass" if (i, j) in inside else outside) for i in range(w)] for j in range(h)]
    return {"tile_size": TILE_SIZE, "tiles": tiles,
            "objects": _scenery(rng, openings, w, h) if objects else []}


def validate(data: dict, path: str = "<generated>") -> Map:
    """The loaded Map, or a MapError: loads strictly, the lanes connect every drivable tile,
    every lane continues into a lane of the next tile at the same point and heading, every lane lies on
    a closed cycle of lanes, and no object reaches a drivable tile."""
    m = parse_map(data, path, strict=True)
    successors = lane_successors(m)
    links: dict[Cell, set[Cell]] = {}
    for (a, _), nxt in successors.items():
        for b, _ in nxt:
            links.setdefault(a, set()).add(b)
            links.setdefault(b, set()).add(a)
    first = min(links)
    seen, todo = {first}, [first]
    while todo:
        for n in links[todo.pop()] - seen:
            seen.add(n)
            todo.append(n)
    if len(seen) != len(m.drivable_tiles()):
        raise MapError(f"{path}: the lanes do not connect the drivable tiles ({len(seen)} of "
                       f"{len(m.drivable_tiles())} reached from tile {list(first)})")
    if not all(_on_cycle(successors)):
        raise MapError(f"{path}: some lanes lie on no closed cycle of lanes")
    for o in m.objects:
        if m.reaches_drivable(o):
            raise MapError(f"{path}: object {o.name} ({o.kind}) reaches a drivable tile")
    return m


def lane_successors(m: Map) -> dict[tuple[Cell, int], list[tuple[Cell, int]]]:
    """Directed lanes (tile, path index in lanes.py's geometry) -> the lanes of the next tile
    that start where it ends, with its heading; a MapError where a lane ends at an edge with
    nothing to continue it."""
    g, out = geometry(m), {}
    for key, cps in g.control.items():
        for p, c in enumerate(cps):
            end, t = c[3], (c[3] - c[2]) / np.linalg.norm(c[3] - c[2])
            nxt = m.tile_at(*(end + 1e-3 * t))
            found = []
            if nxt in g.control:
                starts = g.control[nxt]
                t0 = starts[:, 1] - starts[:, 0]
                t0 = t0 / np.linalg.norm(t0, axis=1, keepdims=True)
                gap = np.linalg.norm(starts[:, 0] - end, axis=1)
                found = [(nxt, int(q)) for q in np.flatnonzero((gap < 1e-6) & (t0 @ t > 1 - 1e-9))]
            if not found:
                raise MapError(f"{m.path}: the lane of tile {list(key)} ({m.tile(*key).kind}) ends at "
                               f"({end[0]:.3f}, {end[1]:.3f}) m with no lane of the next tile to join")
            out[(key, p)] = found
    return out


def _on_cycle(successors: dict) -> list[bool]:
    """For each lane, whether it can be driven back to (Kosaraju: it shares a strongly
    connected component with another lane, or follows itself)."""
    order, visited = [], set()
    for root in successors:
        if root in visited:
            continue
        visited.add(root)
        stack = [(root, iter(successors[root]))]
        while stack:
            node, it = stack[-1]
            nxt = next((n for n in it if n not in visited), None)
            if nxt is None:
                order.append(node)
                stack.pop()
            else:
                visited.add(nxt)
                stack.append((nxt, iter(successors[nxt])))
    reverse: dict = {n: [] for n in successors}
    for a, bs in successors.items():
        for b in bs:
            reverse[b].append(a)
    component: dict = {}
    for root in reversed(order):
        if root in component:
            continue
        component[root], todo = root, [root]
        while todo:
            for b in reverse[todo.pop()]:
                if b not in component:
                    component[b] = root
                    todo.append(b)
    sizes: dict = {}
    for c in component.values():
        sizes[c] = sizes.get(c, 0) + 1
    return [sizes[component[n]] > 1 or n in successors[n] for n in successors]


def to_yaml(data: dict, comment: str = "") -> str:
    """A map document as YAML laid out like the shipped maps (one flow list per tile row)."""
    lines = [f"# {line}" for line in comment.splitlines()]
    width = [max(len(row[i]) for row in data["tiles"]) for i in range(len(data["tiles"][0]))]
    lines += [f"tile_size: {data['tile_size']}", "tiles:"]
    lines += ["- [" + ", ".join(t.ljust(width[i]) if i < len(row) - 1 else t
                                for i, t in enumerate(row)) + "]" for row in data["tiles"]]
    body = yaml.safe_dump({"objects": data["objects"]}, default_flow_style=None, sort_keys=False)
    return "\n".join(lines) + "\n" + body


@dataclass(frozen=True)
class MapSpec:
    """Generated maps of one split and size range; `draw` gives one per env reset."""

    split: str = "train"
    """train | test (SPLITS)."""
    width: tuple[int, int] | None = None
    """Tiles across, an inclusive range, border included; None: SIZE_RANGE (with
    intersections SIZE_RANGE_INTERSECTIONS)."""
    height: tuple[int, int] | None = None
    """Tiles down, the same way."""
    intersections: bool = False
    """Add 3-way and 4-way junctions (sides of at least SIZE_RANGE_INTERSECTIONS[0])."""
    objects: bool = True
    """Scenery off the road."""

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise ValueError(f"split {self.split!r}: use one of {', '.join(SPLITS)}")
        default = SIZE_RANGE_INTERSECTIONS if self.intersections else SIZE_RANGE
        for field_ in ("width", "height"):  # frozen: normalise through object.__setattr__
            value = getattr(self, field_)
            object.__setattr__(self, field_, default if value is None else tuple(int(v) for v in value))
        _size(np.random.default_rng(0), self.size, self.intersections)  # a ValueError now, not at reset

    @property
    def size(self) -> tuple[tuple[int, int], tuple[int, int]]:
        return self.width, self.height  # type: ignore[return-value]

    def seed(self, rng: np.random.Generator) -> int:
        """A seed of the split, drawn from `rng`."""
        lo, hi = SPLITS[self.split]
        return int(rng.integers(lo, hi))

    def name(self, seed: int) -> str:
        """"test:1000007", with the options that are not the defaults ("+6-8x5-9+junctions")."""
        extra = []
        default = SIZE_RANGE_INTERSECTIONS if self.intersections else SIZE_RANGE
        if self.size != (default, default):
            extra.append(f"{self.width[0]}-{self.width[1]}x{self.height[0]}-{self.height[1]}")
        if self.intersections:
            extra.append("junctions")
        if not self.objects:
            extra.append("no-objects")
        return f"{self.split}:{seed}" + "".join(f"+{e}" for e in extra)

    def generate(self, seed: int) -> dict:
        """The map document of `seed`, which must lie in the split."""
        if split_of(seed) != self.split:
            raise ValueError(f"seed {seed} is in the {split_of(seed)} split, not {self.split}")
        return generate_map(seed, self.size, self.intersections, self.objects)

    def load(self, seed: int) -> Map:
        """The Map of `seed`, named as `name(seed)`."""
        name = self.name(seed)
        return parse_map(self.generate(seed), f"<generated {name}>", name)

    def draw(self, rng: np.random.Generator) -> Map:
        """A map of the split drawn with `rng` (the env's np_random: seeded resets reproduce)."""
        return self.load(self.seed(rng))


def parse_generated(name: str) -> tuple[MapSpec, int] | None:
    """A generated map's name -> (spec, seed), the inverse of MapSpec.name: "train:42",
    "test:1000007", optionally "+6-8x5-9" (width and height ranges), "+junctions",
    "+no-objects". None for a name of another form (a shipped map or a path)."""
    head, *extra = name.split("+")
    split, sep, number = head.partition(":")
    if not sep or split not in SPLITS or not number.isdigit():
        return None
    options: dict = {"split": split}
    for e in extra:
        if e == "junctions":
            options["intersections"] = True
        elif e == "no-objects":
            options["objects"] = False
        elif re.fullmatch(r"\d+-\d+x\d+-\d+", e):
            wl, wh, hl, hh = map(int, re.findall(r"\d+", e))
            options["width"], options["height"] = (wl, wh), (hl, hh)
        else:
            raise ValueError(f"generated map {name!r}: unknown option {e!r} "
                             "(known: +WLO-WHIxHLO-HHI, +junctions, +no-objects)")
    seed = int(number)
    if split_of(seed) != split:
        raise ValueError(f"generated map {name!r}: seed {seed} is not in the {split} split ({_split_ranges()})")
    return MapSpec(**options), seed


def load_named(name: str | Path) -> Map:
    """A shipped map ('loop'), a generated one ('test:1000007+junctions') or a YAML path."""
    parsed = parse_generated(str(name))
    if parsed is None:
        return load_map(name)
    spec, seed = parsed
    return spec.load(seed)
