"""Community maps load as gym-duckietown loads them, with one warning each; strict raises.

duckietown-world's gd1 maps are not shipped in any cached wheel here, so the cases that
failed are reproduced by small maps in tests/data/community/.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from driving.sim.camera import CameraParams
from driving.sim.scene import RenderParams, Scene
from driving.world.lanes import lane_pose
from driving.world.map import MapError, MapWarning, load_map

DATA = Path(__file__).parent / "data" / "community"
CASES = {
    "floor_tag_off_map": "object 'tag_off_map': position (1.20, 3.42) m is off the map",
    "checkerboard": "object 'board_on_grass': unknown kind 'checkerboard'",
    "start_tile_outside": "'start_tile' [1, 1] is off the map (1 x 3 tiles); ignored",
    "typo_key": "unknown top-level keys ['start_pos'] are ignored",
}


def load_with_warnings(name: str, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = load_map(DATA / f"{name}.yaml", **kw)
    return m, [w for w in caught if issubclass(w.category, MapWarning)]


@pytest.mark.parametrize("name", sorted(CASES))
def test_each_community_case_loads_with_one_warning_naming_file_and_object(name):
    m, caught = load_with_warnings(name)
    assert len(caught) == 1
    text = str(caught[0].message)
    assert str(DATA / f"{name}.yaml") in text and CASES[name] in text


@pytest.mark.parametrize("name", sorted(CASES))
def test_strict_raises_instead(name):
    with pytest.raises(MapError, match="strict") as err:
        load_map(DATA / f"{name}.yaml", strict=True)
    assert str(DATA / f"{name}.yaml") in str(err.value) and CASES[name] in str(err.value)


def test_a_decorative_object_off_the_map_is_skipped_and_the_rest_kept():
    m, _ = load_with_warnings("floor_tag_off_map")
    assert [o.name for o in m.objects] == ["duckie_on_map"]


def test_an_unknown_kind_collides_only_where_it_reaches_a_drivable_tile():
    m, _ = load_with_warnings("checkerboard")
    by_name = {o.name: o for o in m.objects}
    assert not by_name["board_on_grass"].collidable
    assert by_name["board_on_road"].collidable


def test_an_impossible_start_tile_is_ignored():
    m, _ = load_with_warnings("start_tile_outside")
    assert m.start_tile is None


def test_an_unknown_kind_is_drawn_as_a_generic_box():
    m, _ = load_with_warnings("checkerboard")
    s = Scene(m, RenderParams(backend="tiny"), CameraParams(), 80, 60)
    x, y = m.tile_center(1, 1)
    img = s.render_camera(x + 0.15, y - 0.6 * m.tile_size, 0.0)  # looking east at the road board
    bodies = len(s.object_ids)
    s.close()
    assert bodies == 2 and img.shape == (60, 80, 3)
    # the box is in the picture: without it the same view changes
    bare = replace(m, objects=[o for o in m.objects if o.name != "board_on_road"])
    s = Scene(bare, RenderParams(backend="tiny"), CameraParams(), 80, 60)
    without = s.render_camera(x + 0.15, y - 0.6 * m.tile_size, 0.0)
    s.close()
    changed = np.abs(img.astype(int) - without.astype(int)).max(axis=2) > 30
    assert changed.mean() > 0.01, changed.mean()  # 2.9 % of the pixels here


# gym-duckietown's start of each map, by hand from its reset (x = i * tile_size + p[0][0],
# z = j * tile_size + p[0][2] for start_tile (i, j)) and in duckdrive's world frame
# (y = rows * tile_size - z): start tile, gym-duckietown (x, z), world (x, y, heading).
GD_STARTS = {
    "mooc_modcon_start": ((2, 2), (1.65, 1.4625), (1.65, 7 * 0.585 - 1.4625, 0.0)),
    "calibration_ext_start": ((0, 3), (0.48, 2.0475), (0.48, 7 * 0.585 - 2.0475, 0.0)),
}


@pytest.mark.parametrize("name", sorted(GD_STARTS))
def test_start_pose_lands_where_gym_duckietown_starts_on_the_road(name):
    tile, (gx, gz), world = GD_STARTS[name]
    m, caught = load_with_warnings(name)
    assert not caught
    assert (tile[0] * m.tile_size + 0.48, tile[1] * m.tile_size + 0.2925) == pytest.approx((gx, gz))
    assert m.start_pose == pytest.approx(world)
    assert m.tile_at(*m.start_pose[:2]) == tile
    assert lane_pose(m, m.start_pose[:2], m.start_pose[2]) is not None  # on the road


def test_a_start_pose_on_a_map_without_road_loads_with_the_start_tiles_warning():
    m, caught = load_with_warnings("calibration_int_start")
    messages = " | ".join(str(w.message) for w in caught)
    assert len(caught) == 2 and "unknown kind 'checkerboard'" in messages
    assert "'start_tile' [0, 3] is on a asphalt tile" in messages
    assert m.start_pose == pytest.approx((0.48, 7 * 0.585 - 2.0475, 0.0))
