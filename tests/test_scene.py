"""Scenes in the shared client: the same pose gives the same pixels in any scene, nothing
parked shows in a camera, a scene loads another map in place, textures are checked before
they are baked, and what a process builds stops growing once every look was seen."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from driving.analysis.bench_memory import loop_tiles
from driving.sim import sensors
from driving.sim.camera import CameraParams
from driving.sim.client import BodyPool, SharedClient
from driving.sim.ground import GroundShapes, ground_pieces
from driving.sim.scene import RenderParams, Scene, egl_available
from driving.sim.sensors import PRESETS, RangeSensor, RayWorld, Solid
from driving.sim.textures import (
    GL_MAX_TEXTURE_SIZE,
    check_ground_texture,
    ground_texture,
    tile_look,
    tile_texture,
)
from driving.world.map import MapError, load_map, parse_map

BACKENDS = ["tiny", pytest.param("egl", marks=pytest.mark.skipif(
    not egl_available()[0], reason="no EGL here"))]
POSES = [(1.2, 1.0, math.pi / 2), (2.0, 2.3, 0.3), (0.9, 0.5, -2.0)]
ROOT = Path(__file__).resolve().parents[1]


def scene(m, backend: str, far: float = 8.0, **render) -> Scene:
    return Scene(m, RenderParams(backend=backend, **render), CameraParams(far=far), 80, 60)


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_same_pose_gives_the_same_pixels_in_every_scene_slot(backend):
    m = load_map("loop_obstacles")
    first = scene(m, backend)
    ref = [first.render_camera(*pose) for pose in POSES]
    others = [scene(load_map("town"), backend)] + [scene(m, backend) for _ in range(3)]
    for s in others[1:] + [first]:
        for pose, want in zip(POSES, ref, strict=True):
            others[0].render_camera(1.0, 1.0, 0.0)  # another scene takes the stage in between
            assert np.array_equal(s.render_camera(*pose), want)
    for s in [first] + others:
        s.close()


def _long_map(objects: bool):
    """84 tiles (49 m) east-west, a road along the middle row; with houses everywhere else."""
    w = 84
    rows = [["grass"] * w, ["straight/E"] * w, ["grass"] * w]
    objs = {f"h{i}": {"kind": "house", "pos": [i + 0.5, r + 0.5], "height": 0.5}
            for i in range(0, w, 2) for r in (0, 2)} if objects else {}
    return parse_map({"tile_size": 0.585, "tiles": rows, "objects": objs}, f"<long {objects}>")


def test_a_second_large_map_never_shows_in_the_first_ones_camera():
    a = scene(_long_map(False), "tiny", far=30.0, px_per_tile=8)
    w = a.map.extent[0]
    poses = [(w - 0.3, 1.0, 0.0), (0.3, 1.0, math.pi), (w / 2, 1.0, 0.0)]
    before = [a.render_camera(*pose) for pose in poses]
    b = scene(_long_map(True), "tiny", far=30.0, px_per_tile=8)
    b.render_camera(w / 2, 1.0, 0.0)
    for pose, want in zip(poses, before, strict=True):
        assert np.array_equal(a.render_camera(*pose), want)
    for g in SharedClient.groups:  # parked groups keep a far plane from each other
        for h in SharedClient.groups:
            if g is not h and g.host is None and h.host is None:
                assert (g.parking + g.lo - h.parking - h.hi >= SharedClient.reach
                        or h.parking + h.lo - g.parking - g.hi >= SharedClient.reach)
    a.close()
    b.close()


def test_a_ray_world_shows_only_in_its_own_scenes_camera_and_reads_the_same_anywhere():
    m = load_map("loop")
    sa, sb = scene(m, "tiny"), scene(m, "tiny")
    pose = (1.0, 1.0, 0.0)
    empty = sb.render_camera(*pose)
    wa, wb = RayWorld(sa.client, sa.offset), RayWorld(sb.client, sb.offset)
    box = [Solid("box", 1.5, 1.0, 0.0, 0.2, 0.2, 0.2)]
    wa.set_solids(box)
    assert not np.array_equal(sa.render_camera(*pose), empty)  # A's box in A's camera
    assert np.array_equal(sb.render_camera(*pose), empty)  # ... never in B's
    wb.set_solids(box)
    sensor = RangeSensor(PRESETS["laser20"])
    assert np.array_equal(wa.cast(sensor, *pose), wb.cast(sensor, *pose))
    for thing in (wa, wb, sa, sb):
        thing.close()


def test_a_ground_texture_over_the_gl_limit_is_a_map_error_naming_map_and_limit():
    wide = parse_map({"tile_size": 0.585, "tiles": [["straight/E"] * 100]}, "maps/wide.yaml")
    with pytest.raises(MapError, match=rf"maps/wide.yaml: map 'wide' needs a 16640 x 16640 .*"
                                       rf"GL limit of {GL_MAX_TEXTURE_SIZE}.*px_per_tile <= 157"):
        scene(wide, "tiny")
    check_ground_texture(wide, 157, available=1 << 40)
    with pytest.raises(MapError, match=r"wide.yaml: .* GiB are available; set render.px_per_tile <= "):
        check_ground_texture(wide, 157, available=1 << 30)


def test_px_per_tile_must_be_a_positive_integer():
    with pytest.raises(ValueError, match="render.px_per_tile: must be a positive integer"):
        scene(load_map("straight"), "tiny", px_per_tile=0)


def test_make_close_cycles_and_map_switches_keep_memory_bounded_and_frames_identical():
    """A small soak in a fresh process (the suite's own open envs would keep the client busy)."""
    code = ("import json, sys; sys.path.insert(0, 'scripts'); from soak_scenes import soak; "
            "print(json.dumps(soak(cycles=24, n_maps=6, steps=300, backend='tiny', warmup=12, "
            "switches=60)))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=120, check=True)
    record = json.loads(out.stdout.strip().splitlines()[-1])
    assert record["frames_identical_across_cycles"]
    assert record["cycle_growth_after_warmup_mb"] < 40, record
    assert record["step_growth_mb"] < 20, record
    assert record["switch_growth_mb"] < 20, record


def _loop(w: int, h: int, margin: int = 1, objects: dict | None = None):
    """A counter-clockwise loop of w x h tiles with `margin` tiles of grass around it."""
    rows = loop_tiles(w + 2 * margin, h + 2 * margin, w, h, col=margin, row=margin)
    return parse_map({"tile_size": 0.585, "tiles": rows, "objects": objects or {}}, f"<loop {w}x{h}>")


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_map_loaded_in_place_draws_what_a_new_scene_of_that_map_draws(backend):
    first, second = load_map("loop_obstacles"), load_map("town")
    s = scene(first, backend)
    before = [s.render_camera(*pose) for pose in POSES]
    s.load_map(second)
    assert s.map is second and len(s.object_ids) == len(second.objects)
    moved = [s.render_camera(*pose) for pose in POSES]
    fresh = scene(second, backend)
    for pose, got in zip(POSES, moved, strict=True):
        assert np.array_equal(fresh.render_camera(*pose), got)
    fresh.close()
    s.load_map(first)
    for pose, want in zip(POSES, before, strict=True):
        assert np.array_equal(s.render_camera(*pose), want)
    s.close()


def test_map_switches_and_make_close_cycles_build_no_body_once_every_look_was_seen():
    """Bodies and ground shapes are what the EGL plugin never frees: their count is the memory."""
    maps = [_loop(w, h, margin, {"d": {"kind": "duckie", "pos": [0.5, 0.5], "height": 0.06}}
                  if w == 3 else None)
            for w, h, margin in ((2, 2, 1), (5, 3, 2), (3, 6, 1), (4, 4, 2))]
    s = scene(maps[0], "tiny")
    for m in maps:  # every look once
        s.load_map(m)
    s.close()
    for m in maps:
        scene(m, "tiny").close()
    bodies, shapes = s_bodies(), len(GroundShapes.shapes)
    s = scene(maps[-1], "tiny")
    for k in range(12):
        s.load_map(maps[k % len(maps)])
        s.render_camera(1.0, 1.0, 0.0)
    s.close()
    for k in range(8):
        scene(maps[k % len(maps)], "tiny").close()
    assert (s_bodies(), len(GroundShapes.shapes)) == (bodies, shapes)
    ray_bodies = sum(len(b) for b in sensors._Pool.bodies.values())  # the ray worlds' own pool
    assert BodyPool.count() == bodies - ray_bodies  # every scene is closed: all wait in the pool


def s_bodies() -> int:
    return SharedClient.client.getNumBodies()


def test_the_ground_is_road_tiles_and_blocks_of_each_kind_covering_its_square_once():
    m = _loop(7, 2, margin=1)
    g = ground_texture(m, 8)
    n = g.side // g.px_per_tile
    cover = np.zeros((n, n), int)
    for piece in ground_pieces(m, g):
        c, r = round((piece.x - g.x0) / m.tile_size), round((piece.y - g.y0) / m.tile_size)
        cover[r:r + piece.span, c:c + piece.span] += 1
        assert piece.span & (piece.span - 1) == 0  # a power of two: a bounded set of shapes
        for dr in range(piece.span):  # every tile under a piece is of the piece's kind
            for dc in range(piece.span):
                i, j = c + dc - g.margin_tiles, m.height - 1 - (r + dr - g.margin_tiles)
                t = m.tile(i, j)
                want = ("floor", "-") if t is None else tile_look(t)
                assert (piece.kind, piece.orientation) == want
    assert (cover == 1).all()
    road = sum(t.drivable for row in m.tiles for t in row)
    assert len(ground_pieces(m, g)) < road + (n * n - road) / 2


def test_the_ground_image_lays_out_the_same_tile_textures_the_camera_draws():
    m = _loop(3, 2, margin=0)
    g = ground_texture(m, 16)
    top = g.side // 16 - g.margin_tiles - m.height  # floor rows north of a map wider than tall
    for row in m.tiles:
        for t in row:
            r, c = (top + t.j) * 16, (g.margin_tiles + t.i) * 16
            assert np.array_equal(g.image[r:r + 16, c:c + 16], tile_texture(*tile_look(t), 16))
    assert np.array_equal(g.image[:16, :16], tile_texture("floor", "-", 16))
    assert not np.array_equal(tile_texture("straight", "E", 16), tile_texture("straight", "N", 16))


def test_a_baked_ground_is_one_texture_per_map_and_unknown_styles_are_errors():
    m = load_map("loop")
    assert len(ground_pieces(m, ground_texture(m, 8, style="baked"))) == 1
    with pytest.raises(ValueError, match="render.ground: 'mosaic' is not one of"):
        ground_texture(m, 8, style="mosaic")
    with pytest.raises(ValueError, match="render.ground: 'mosaic' is not one of"):
        scene(m, "tiny", ground="mosaic")
