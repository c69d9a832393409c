"""Maps and lane geometry: hand-worked values on every tile kind and orientation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from driving.world.lanes import LANE_OFFSET, geometry, lane_pose
from driving.world.map import MapError, MapWarning, available_maps, load_map, parse_map

TS = 0.585
HEADING = {"N": math.pi / 2, "E": 0.0, "S": -math.pi / 2, "W": math.pi}
UNIT = {"N": (0.0, 1.0), "E": (1.0, 0.0), "S": (0.0, -1.0), "W": (-1.0, 0.0)}


def one_tile(kind: str, orient: str):
    """A 3 x 3 grass map with one tile in the middle."""
    rows = [["grass"] * 3 for _ in range(3)]
    rows[1][1] = f"{kind}/{orient}"
    return parse_map({"tile_size": TS, "tiles": rows})


def right_of(h):
    return np.array([h[1], -h[0]])


def test_shipped_maps_load_and_are_at_least_six():
    names = available_maps()
    for required in ("straight", "loop", "large_loop", "zigzag", "town", "loop_obstacles"):
        assert required in names
    large = load_map("large_loop")
    assert (large.width, large.height) == (8, 7)
    town = load_map("town")
    kinds = {t.kind for t in town.drivable_tiles()}
    assert {"3way_left", "4way"} <= kinds
    obst = load_map("loop_obstacles")
    assert {o.kind for o in obst.objects} >= {"duckie", "cone"}


def test_gym_duckietown_style_map_loads_unchanged(tmp_path):
    m = load_map(__file__.replace("test_world.py", "data/gd_style.yaml"))
    assert m.tile(0, 0).kind == "floor" and not m.tile(0, 0).drivable
    assert m.tile(1, 1).kind == "curve_left" and m.tile(1, 1).orientation == "W"
    duckie = m.objects[0]
    # pos (2.1, 2.9) in tile units, rows downward -> world y = (4 - 2.9) * ts.
    assert duckie.x == pytest.approx(2.1 * TS) and duckie.y == pytest.approx(1.1 * TS)
    assert duckie.heading == pytest.approx(math.pi) and duckie.optional
    assert m.objects[2].height == pytest.approx(0.5 * 0.12)
    assert m.start_tile == (1, 1)


def test_pose_forms_agree():
    """The same object placed by pos, pose, place and attach lands in one spot."""
    h = 4
    base = {"tile_size": TS, "tiles": [["grass"] * 4 for _ in range(h)]}
    # pos (1.5, 2.5): middle of column 1, row 2 (from the top) -> row 1 from the bottom.
    objs = {
        "by_pos": {"kind": "duckie", "pos": [1.5, 2.5], "rotate": 30},
        "by_pose": {"kind": "duckie", "pose": {"~SE2Transform": {"p": [1.5 * TS, 1.5 * TS], "theta_deg": 30}}},
        "by_place": {"kind": "duckie", "place": {"tile": [1, 1], "relative": {"~SE2Transform": {"p": [0, 0], "theta_deg": 30}}}},
    }
    m = parse_map({**base, "objects": objs})
    xs = {(round(o.x, 6), round(o.y, 6), round(o.heading, 6)) for o in m.objects}
    assert len(xs) == 1
    att = parse_map({**base, "objects": {"s": {"kind": "sign_stop", "attach": {"tile": [1, 1], "slot": 0}, "rotate": 0}}})
    assert att.objects[0].x == pytest.approx((1 + 0.09) * TS)
    assert att.objects[0].y == pytest.approx((1 + 0.035) * TS)


@pytest.mark.parametrize("data, needle", [
    ([1, 2], "YAML mapping"),
    ({"tiles": [["straight/N"]]}, "tile_size"),
    ({"tile_size": TS, "tiles": [["straight/N", "grass"], ["grass"]]}, "row 1"),
    ({"tile_size": TS, "tiles": [["grass", "roundabout/N"]]}, "row 0, column 1: unknown tile kind 'roundabout'"),
    ({"tile_size": TS, "tiles": [["straight/Q"]]}, "bad orientation 'Q'"),
    ({"tile_size": TS, "tiles": [["grass"]], "objects": [{"kind": "duckie", "pos": [9, 9]}]}, "object 'object0'"),
    ({"tile_size": TS, "tiles": [["grass"]], "objects": [{"kind": "duckie"}]}, "no pose"),
    ({"tile_size": float("inf"), "tiles": [["straight/N"]]}, "'tile_size' (metres) must be finite"),
    ({"tile_size": 1e9, "tiles": [["straight/N"]]}, "'tile_size' (metres) must be in [0.05, 10]"),
    ({"tile_size": float("nan"), "tiles": [["straight/N"]]}, "'tile_size' (metres) must be finite"),
    ({"tile_size": "wide", "tiles": [["straight/N"]]}, "'tile_size' (metres) must be a number"),
    ({"tile_size": True, "tiles": [["straight/N"]]}, "'tile_size' (metres) must be a number"),
    ({"tile_size": TS, "tiles": [["grass"]], "objects": {"d": {"kind": "duckie", "pos": [0.5, 0.5], "height": "tall"}}},
     "object 'd': 'height' (metres) must be a number, got 'tall'"),
    ({"tile_size": TS, "tiles": [["grass"]], "objects": {"d": {"kind": "duckie", "pos": [0.5, 0.5], "rotate": "left"}}},
     "object 'd': 'rotate' must be a number"),
    ({"tile_size": TS, "tiles": [["grass"]], "objects": {"d": {"kind": "duckie", "pos": [0.5, 0.5], "scale": [1]}}},
     "object 'd': 'scale' must be a number"),
    ({"tile_size": TS, "tiles": [["grass"]], "objects": {"d": {"kind": "duckie", "pos": [0.5, 0.5], "height": -0.1}}},
     "object 'd': 'height' (metres) must be in [0, 50]"),
    ({"tile_size": TS, "tiles": [["grass"]], "objects": {"d": {"kind": "duckie", "pos": ["a", 0.5]}}},
     "object 'd': 'pos' (tile units)[0] must be a number"),
    ({"tile_size": TS, "tiles": [["grass"]], "objects": {"d": {"kind": "duckie", "pos": [0.5, 0.5], "optional": "yes"}}},
     "object 'd': 'optional' must be true or false"),
    ({"tile_size": TS, "tiles": [["grass"]], "objects": {"s": {"kind": "sign_stop", "attach": {"tile": [0, 0], "slot": [1]}}}},
     "object 's': 'attach' needs tile: [i, j] and slot 0..7"),
    ({"tile_size": TS, "tiles": [["straight/N"]], "start_tile": [0.0, 0]}, "'start_tile' must be [i, j] of integers"),
    ({"tile_size": TS, "tiles": [["straight/N"]], "start_pose": [5.0, 0.3, 90]}, "'start_pose' (5.00, 0.30) m is off the map"),
    ({"tile_size": TS, "tiles": [["straight/N", "grass"]], "start_pose": [0.88, 0.3, 90]}, "is off the road"),
    ({"tile_size": TS, "tiles": [["straight/N"]], "start_pose": {"x": 1}}, "'start_pose' must be"),
    ({"tile_size": TS, "tiles": [[]]}, "tiles row 0 must be a non-empty list"),
])
def test_bad_maps_name_file_and_field(data, needle, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(MapError) as err:
        load_map(path)
    assert str(path) in str(err.value) and needle in str(err.value)


def test_unknown_kind_is_an_error_when_strict(tmp_path):
    path = tmp_path / "ufo.yaml"
    path.write_text(yaml.safe_dump({"tile_size": TS, "tiles": [["grass"]],
                                    "objects": {"ufo": {"kind": "ufo", "pos": [0.5, 0.5]}}}))
    with pytest.raises(MapError, match=r"ufo.yaml: object 'ufo': unknown kind 'ufo'.*\(strict\)"):
        load_map(path, strict=True)


def test_a_map_too_large_to_parse_is_refused_before_building_tiles():
    row = ["grass"] * 1000
    with pytest.raises(MapError, match="huge: 1000 x 1000 tiles is too large"):
        parse_map({"tile_size": TS, "tiles": [row] * 1000}, "huge")
    with pytest.raises(MapError, match="tall: 1 x 129 tiles is too large"):
        parse_map({"tile_size": TS, "tiles": [["grass"]] * 129}, "tall")


def test_start_pose_on_the_road_loads_in_both_forms():
    tiles = [["straight/N"]]
    m = parse_map({"tile_size": TS, "tiles": tiles, "start_pose": [0.22, 0.3, 90]})
    assert m.start_pose == pytest.approx((0.22, 0.3, math.pi / 2))
    g = parse_map({"tile_size": TS, "tiles": tiles, "start_pose": [[0.22, 0.0, 0.2], 1.0]})
    assert g.start_pose == pytest.approx((0.22, TS - 0.2, 1.0))


def test_start_pose_is_relative_to_the_start_tile_as_gym_duckietown_reads_it():
    # Two columns, three rows of road; start_tile [1, 2] is column 1 of the bottom row.
    # gym-duckietown's reset: x = 1 * TS + 0.4, z = 2 * TS + 0.3 (z counts rows downward),
    # so world y = 3 * TS - z = TS - 0.3.
    data = {"tile_size": TS, "tiles": [["straight/N", "straight/N"]] * 3,
            "start_tile": [1, 2], "start_pose": [[0.4, 0.0, 0.3], 1.5]}
    m = parse_map(data)
    assert m.start_pose == pytest.approx((TS + 0.4, TS - 0.3, 1.5))
    assert m.tile_at(*m.start_pose[:2]) == (1, 2)


def test_a_start_pose_without_a_start_tile_is_ignored_with_a_warning_where_tiles_are_drawn():
    # gym-duckietown adds the pose to a drivable tile drawn at each reset: no one pose to keep.
    data = {"tile_size": TS, "tiles": [["straight/N", "straight/N"]], "start_pose": [[0.3, 0.0, 0.3], 0.0]}
    with pytest.warns(MapWarning, match=r"mixed: 'start_pose' .* is relative to the start tile.*ignored"):
        m = parse_map(data, "mixed")
    assert m.start_pose is None
    with pytest.raises(MapError, match=r"mixed: 'start_pose' .*\(strict\)"):
        parse_map(data, "mixed", strict=True)


def test_a_start_pose_on_a_map_without_road_needs_only_to_be_on_the_map():
    # An arena (goal navigation) has no road; gym-duckietown's calibration_map_int is one.
    data = {"tile_size": TS, "tiles": [["asphalt"] * 2] * 2, "start_tile": [1, 0],
            "start_pose": [[0.2, 0.0, 0.1], 0.0]}
    with pytest.warns(MapWarning, match="'start_tile' \\[1, 0\\] is on a asphalt tile"):
        m = parse_map(data, "arena")
    assert m.start_pose == pytest.approx((TS + 0.2, 2 * TS - 0.1, 0.0))


def test_a_map_without_road_has_no_lane_geometry(tmp_path):
    path = tmp_path / "field.yaml"
    path.write_text(yaml.safe_dump({"tile_size": TS, "tiles": [["grass", "floor"]]}))
    m = load_map(path)  # arenas (goal navigation) are maps without road
    with pytest.raises(MapError, match=r"field.yaml: no drivable tile \(only floor, grass\)"):
        geometry(m)


def test_unparseable_yaml_names_file(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("tiles: [[straight/N\n")
    with pytest.raises(MapError, match="broken.yaml: not valid YAML"):
        load_map(path)


@pytest.mark.parametrize("orient", ["N", "E", "S", "W"])
def test_straight_tile_hand_values(orient):
    m = one_tile("straight", orient)
    c = np.array(m.tile_center(1, 1))
    h = np.array(UNIT[orient])
    on_right = c + LANE_OFFSET * TS * right_of(h)
    lp = lane_pose(m, on_right, HEADING[orient])
    assert lp.dist == pytest.approx(0.0, abs=1e-9) and lp.dot_dir == pytest.approx(1.0)
    assert lp.angle == pytest.approx(0.0, abs=1e-9) and lp.tile == (1, 1)
    # On the left lane's centre, facing the same way: dist = lane width (0.234 m).
    on_left = c - LANE_OFFSET * TS * right_of(h)
    lp = lane_pose(m, on_left, HEADING[orient])
    assert lp.dist == pytest.approx(0.4 * TS) and lp.dot_dir == pytest.approx(1.0)
    # Turned 30 degrees left of the lane: angle +30 deg, dot_dir cos 30.
    lp = lane_pose(m, on_right + 0.05 * h, HEADING[orient] + math.radians(30))
    assert lp.angle == pytest.approx(math.radians(30)) and lp.dot_dir == pytest.approx(math.cos(math.radians(30)))
    # 3 cm right of the right lane centre: dist -0.03.
    lp = lane_pose(m, on_right + 0.03 * right_of(h), HEADING[orient])
    assert lp.dist == pytest.approx(-0.03)


TURN = {"curve_left": 1, "curve_right": -1}


def rot(v, a):
    c, s = math.cos(a), math.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


@pytest.mark.parametrize("kind", ["curve_left", "curve_right"])
@pytest.mark.parametrize("orient", ["N", "E", "S", "W"])
def test_curve_tile_hand_values(kind, orient):
    """Enter heading `orient`; the right lane is a quarter circle about the inner corner."""
    m = one_tile(kind, orient)
    c = np.array(m.tile_center(1, 1))
    h_in = np.array(UNIT[orient])
    turn = TURN[kind]
    side = -right_of(h_in) if turn > 0 else right_of(h_in)  # towards the pivot
    pivot = c - 0.5 * TS * h_in + 0.5 * TS * side
    r = (0.7 if turn > 0 else 0.3) * TS
    # The 45-degree point of the arc.
    start_dir = -side  # from pivot to the entry point
    mid_dir = rot(start_dir, turn * math.pi / 4)
    point = pivot + r * mid_dir
    tangent = rot(h_in, turn * math.pi / 4)
    heading = math.atan2(tangent[1], tangent[0])
    lp = lane_pose(m, point, heading)
    assert lp.dist == pytest.approx(0.0, abs=2e-4)
    assert lp.dot_dir == pytest.approx(1.0, abs=1e-6)
    assert lp.curvature == pytest.approx(turn / r, rel=0.02)
    # 5 cm towards the pivot is to the left for a left turn, right for a right turn.
    lp = lane_pose(m, point - 0.05 * mid_dir, heading)
    assert lp.dist == pytest.approx(0.05 * turn, abs=2e-4)
    # Entry point of the right lane: on the tile edge, 0.2 tile right of the centre line.
    entry = c - 0.5 * TS * h_in + LANE_OFFSET * TS * right_of(h_in) + 0.01 * h_in
    lp = lane_pose(m, entry, HEADING[orient])
    # 1 cm in, a 0.3-tile arc has turned 0.057 rad: cos = 0.998.
    assert lp.dist == pytest.approx(0.0, abs=1e-3) and lp.dot_dir == pytest.approx(1.0, abs=3e-3)


@pytest.mark.parametrize("kind, n_paths, openings", [
    ("3way_left", 6, {"S", "N", "W"}), ("3way_right", 6, {"S", "N", "E"}), ("4way", 12, {"N", "E", "S", "W"}),
])
@pytest.mark.parametrize("orient", ["N", "E", "S", "W"])
def test_intersections_have_every_turning_path(kind, n_paths, openings, orient):
    m = one_tile(kind, orient)
    g = geometry(m)
    cps = g.control[(1, 1)]
    assert len(cps) == n_paths
    c = np.array(m.tile_center(1, 1))
    # Entering straight on (heading `orient`), on the right lane: dist 0, aligned.
    h = np.array(UNIT[orient])
    p = c - 0.3 * TS * h + LANE_OFFSET * TS * right_of(h)
    lp = lane_pose(m, p, HEADING[orient])
    assert lp.dist == pytest.approx(0.0, abs=1e-6) and lp.dot_dir == pytest.approx(1.0)
    # Every path starts and ends on an open edge midpoint +- the lane offset.
    a = math.atan2(h[1], h[0]) - math.pi / 2  # rotation from canonical N
    world_openings = set()
    for e in openings:
        v = rot(np.array(UNIT[e]), a)
        world_openings.add(min(UNIT, key=lambda k: np.linalg.norm(np.array(UNIT[k]) - v)))
    for path in cps:
        for end in (path[0], path[-1]):
            rel = (end - c) / TS
            edge = max(UNIT, key=lambda k: float(np.dot(UNIT[k], rel)))
            assert float(np.dot(UNIT[edge], rel)) == pytest.approx(0.5)
            assert edge in world_openings


def test_off_drivable_area_is_none():
    m = one_tile("straight", "N")
    assert lane_pose(m, m.tile_center(0, 0), 0.0) is None
    assert lane_pose(m, (-1.0, -1.0), 0.0) is None
    g = geometry(m)
    assert g.on_road(m.tile_center(1, 1)) and not g.on_road(m.tile_center(0, 1))


def test_curve_outer_corner_is_off_road():
    m = one_tile("curve_left", "N")  # pivot at the south-west corner
    c = np.array(m.tile_center(1, 1))
    g = geometry(m)
    assert g.on_road(c)
    assert not g.on_road(c + np.array([0.45, 0.45]) * TS)  # the grass corner opposite the pivot


@pytest.mark.parametrize("name", ["loop", "large_loop", "town", "zigzag", "loop_obstacles", "straight"])
def test_lane_centres_join_without_a_step(name):
    """Each path's exit point is the entry point of a path in the next tile, same direction."""
    m = load_map(name)
    g = geometry(m)
    starts = [(cp[0], cp[1] - cp[0]) for cps in g.control.values() for cp in cps]
    start_pts = np.array([s[0] for s in starts])
    w, h = m.extent
    for key, cps in g.control.items():
        for cp in cps:
            end, d_end = cp[-1], cp[-1] - cp[-2]
            inside = -1e-6 < end[0] < w + 1e-6 and -1e-6 < end[1] < h + 1e-6
            nxt = m.tile_at(*(end + 1e-3 * d_end / np.linalg.norm(d_end)))
            if not inside or nxt is None or not m.tile(*nxt).drivable:
                continue  # the road ends here (zigzag, straight)
            dists = np.linalg.norm(start_pts - end, axis=1)
            k = int(np.argmin(dists))
            assert dists[k] < 1e-9, (name, key, end)
            d0 = starts[k][1]
            assert np.dot(d0, d_end) / (np.linalg.norm(d0) * np.linalg.norm(d_end)) == pytest.approx(1.0)
