"""Scenes in the shared client: the same pose gives the same pixels in any scene, nothing
parked shows in a camera, textures are checked before they are baked, memory stays bounded."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from driving.sim.camera import CameraParams
from driving.sim.client import SharedClient
from driving.sim.scene import RenderParams, Scene, egl_available
from driving.sim.sensors import PRESETS, RangeSensor, RayWorld, Solid
from driving.sim.textures import GL_MAX_TEXTURE_SIZE, check_ground_texture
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


def test_make_close_cycles_keep_memory_bounded_and_frames_identical():
    """A small soak in a fresh process (the suite's own open envs would keep the client busy)."""
    code = ("import json, sys; sys.path.insert(0, 'scripts'); from soak_scenes import soak; "
            "print(json.dumps(soak(cycles=24, n_maps=6, steps=300, backend='tiny', warmup=12)))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=120, check=True)
    record = json.loads(out.stdout.strip().splitlines()[-1])
    assert record["frames_identical_across_cycles"]
    assert record["cycle_growth_after_warmup_mb"] < 40, record
    assert record["step_growth_mb"] < 20, record
