"""A hostile map file costs under a second and a few megabytes: every limit is a MapError naming
the file and the limit, raised before the document is built, and map names stay in the maps folder.
"""

from __future__ import annotations

import time
import tracemalloc
import warnings
from pathlib import Path

import pytest

from driving.world import map as world_map
from driving.world.map import (
    MAPS_DIR,
    MapError,
    MapWarning,
    available_maps,
    load_map,
    load_map_yaml,
)

DATA = Path(__file__).parent / "data"
SECOND = 1.0  # the bound on any refusal, in CPU seconds of this process: other
# processes share this machine's cores, and their load is no cost of the map's
PEAK_BYTES = 32 << 20
HEADER = "tile_size: 0.585\n"
ROAD = "tiles:\n- [straight/N]\n"


def refuse(tmp_path: Path, text: str, needle: str, traced: bool = True) -> MapError:
    """Load `text` as a map file: it must fail with a MapError naming the file and `needle`,
    within SECOND and (traced) under PEAK_BYTES."""
    path = tmp_path / "hostile.yaml"
    path.write_text(text)
    start = time.process_time()
    with pytest.raises(MapError) as err:
        load_map(path)
    elapsed = time.process_time() - start
    assert str(path) in str(err.value) and needle in str(err.value), str(err.value)
    assert elapsed < SECOND, f"{elapsed:.2f} s to refuse"
    if not traced:
        return err.value
    tracemalloc.start()  # a second pass: tracing slows Python down several times
    try:
        with pytest.raises(MapError):
            load_map(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < PEAK_BYTES, f"{peak >> 20} MB to refuse"
    return err.value


def test_objects_repeated_by_alias_are_refused_by_the_node_limit(tmp_path):
    # 80,000 objects in 240 kB: each `*o` repeats a five-node object.
    text = HEADER + ROAD + "duckie: &o {kind: duckie, pos: [0.5, 0.5]}\nobjects: [" + ",".join(["*o"] * 80_000) + "]\n"
    assert len(text) < world_map.MAX_FILE_BYTES
    refuse(tmp_path, text, f"more than {world_map.MAX_YAML_NODES} YAML nodes")


def test_a_tile_grid_repeated_by_alias_is_refused_by_the_node_limit(tmp_path):
    # 500 x 500 tiles in 4 kB.
    text = HEADER + "row: &r [" + ",".join(["grass"] * 500) + "]\ntiles: [" + ",".join(["*r"] * 500) + "]\n"
    refuse(tmp_path, text, f"more than {world_map.MAX_YAML_NODES} YAML nodes")


def test_nested_aliases_that_expand_a_billion_times_are_refused(tmp_path):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 10) + "]" for k in range(1, 9)]
    refuse(tmp_path, HEADER + ROAD + "\n".join(lines) + "\n", "aliases counted at each use")


def test_merge_keys_that_double_at_each_level_are_refused(tmp_path):
    lines = ["m0: &m0 {k: 1}"] + [f"m{k}: &m{k} {{<<: [*m{k - 1}, *m{k - 1}], k{k}: 1}}" for k in range(1, 40)]
    refuse(tmp_path, HEADER + ROAD + "\n".join(lines) + "\n", f"more than {world_map.MAX_YAML_NODES} YAML nodes")


def test_a_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path):
    text = HEADER + "tiles:\n" + ("- [" + ", ".join(["grass"] * 1000) + "]\n") * 2000  # 14 MB
    err = refuse(tmp_path, text, f"over the limit of {world_map.MAX_FILE_BYTES} bytes")
    assert f"{len(text)} bytes" in str(err)


def test_a_long_flat_list_under_the_size_limit_is_refused_by_the_node_limit(tmp_path):
    text = HEADER + "tiles:\n- [" + ",".join(["1"] * 100_000) + "]\n"  # 200 kB, 100,000 nodes
    assert len(text) < world_map.MAX_FILE_BYTES
    # untraced: 12,000 plain nodes hold no more than the 200 kB text, and tracing them takes 10 s
    refuse(tmp_path, text, f"more than {world_map.MAX_YAML_NODES} YAML nodes", traced=False)


@pytest.mark.parametrize("levels", [1000, 100_000])
def test_deep_nesting_is_refused_by_the_depth_limit(tmp_path, levels):
    text = HEADER + "tiles: " + "[" * levels + "]" * levels + "\n"
    refuse(tmp_path, text, f"nested deeper than {world_map.MAX_YAML_DEPTH} levels")


def test_deep_block_nesting_is_refused_by_the_depth_limit(tmp_path):
    text = HEADER + "".join(" " * k + f"k{k}:\n" for k in range(200)) + " " * 200 + "end\n"
    refuse(tmp_path, text, f"nested deeper than {world_map.MAX_YAML_DEPTH} levels")


def test_a_recursive_alias_is_refused(tmp_path):
    refuse(tmp_path, HEADER + "tiles: &t [[straight/N], *t]\n", "alias *t is inside the node it repeats")


def test_a_thousand_and_one_objects_are_refused_before_any_is_read():
    # 7 times robotarium2's 145; each object becomes a body in the sim.
    objects = [{"kind": "duckie", "pos": [0.5, 0.5]}] * 1001
    with pytest.raises(MapError, match="many: 1001 objects, more than 1000"):
        world_map.parse_map({"tile_size": 0.585, "tiles": [["grass"]], "objects": objects}, "many")


def test_a_grid_over_the_side_limit_is_refused_before_its_rows_are_read():
    side = world_map.MAX_TILES_PER_SIDE + 1
    rows = [["grass"] * side] + [None] * (side - 1)  # rows past the first are never looked at
    with pytest.raises(MapError, match=f"wide: {side} x {side} tiles is too large .*at most "
                                       f"{world_map.MAX_TILES_PER_SIDE} a side"):
        world_map.parse_map({"tile_size": 0.585, "tiles": rows}, "wide")


@pytest.mark.parametrize("text, needle", [
    (b"tiles: [[!!int grass]]", b"line 2"),
    (b"tiles: [[!!bool grass]]", b"line 2"),
    (b"tile_size: !!float ''\n" + ROAD.encode(), b"line 1"),
    (b"tile_size: !!float wide\n" + ROAD.encode(), b"line 1"),
    (b"start_tile: !!timestamp grass\n" + (HEADER + ROAD).encode(), b"line 1"),
    (b"start_tile: !!timestamp 2020-13-45\n" + (HEADER + ROAD).encode(), b"line 1"),
    (b"tile_size: " + b"9" * 5000 + b"\n" + ROAD.encode(), b"line 1"),
    # errors PyYAML raises as its own, MapErrors before as now
    (b"objects: !!binary 'AB='\n" + (HEADER + ROAD).encode(), b"line 1"),
    (b"objects: !!python/object/apply:os.system ['echo ran']\n" + (HEADER + ROAD).encode(), b"python/object/apply"),
    (b"objects: !duckie {}\n" + (HEADER + ROAD).encode(), b"!duckie"),
    (b"objects: {[1]: duckie}\n" + (HEADER + ROAD).encode(), b"unhashable"),
    (b"objects: *nowhere\n" + (HEADER + ROAD).encode(), b"undefined alias"),
    (b"a: &x 1\nb: &x 2\n" + (HEADER + ROAD).encode(), b"duplicate anchor"),
    (b"--- 1\n--- 2\n", b"single document"),
    (b"tiles: [\x07]\n", b"special characters"),
    (b"tiles: [[gr\xe4ss]]\n", b"invalid continuation byte"),
], ids=lambda v: v[:24].decode(errors="replace"))
def test_every_yaml_error_is_a_map_error_naming_the_file(tmp_path, text, needle):
    path = tmp_path / "tagged.yaml"
    path.write_bytes(HEADER.encode() + text if text.startswith(b"tiles") else text)
    with pytest.raises(MapError) as err:
        load_map(path)
    assert str(path) in str(err.value) and needle.decode() in str(err.value), str(err.value)


def test_a_huge_integer_is_a_map_error_not_an_overflow():
    with pytest.raises(MapError, match="huge.yaml: 'tile_size' .* must be finite"):
        world_map.parse_map(load_map_yaml(b"tile_size: " + b"9" * 4000, "huge.yaml"), "huge.yaml")


def test_a_map_name_resolves_only_inside_the_maps_folder_and_paths_stay_paths(monkeypatch):
    outside = MAPS_DIR / "../../../tests/data/gd_style.yaml"
    assert outside.resolve().is_file()  # the name below would reach it
    with pytest.raises(MapError, match=r"map '\.\./\.\./\.\./tests/data/gd_style': a map name .*outside"):
        load_map("../../../tests/data/gd_style")
    assert load_map("loop").path == str(MAPS_DIR / "loop.yaml")
    assert load_map(DATA / "gd_style.yaml").name == "gd_style"
    monkeypatch.chdir(DATA)
    assert load_map("gd_style.yaml").name == "gd_style"  # a relative path with the suffix
    assert load_map("../../driving/world/maps/town.yaml").name == "town"
    with pytest.raises(MapError, match="no shipped map of that name"):
        load_map("gd_style")  # a name never looks in the working directory


def test_a_path_that_is_not_a_regular_file_is_refused(tmp_path):
    folder = tmp_path / "folder.yaml"
    folder.mkdir()
    with pytest.raises(MapError, match="folder.yaml: not a regular file"):
        load_map(folder)


def test_every_shipped_and_community_map_loads_far_inside_every_limit():
    paths = [MAPS_DIR / f"{name}.yaml" for name in available_maps()]
    paths += [DATA / "gd_style.yaml"] + sorted((DATA / "community").glob("*.yaml"))
    for path in paths:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", MapWarning)
            m = load_map(path)
        assert path.stat().st_size * 16 < world_map.MAX_FILE_BYTES, path
        assert max(m.width, m.height) * 4 < world_map.MAX_TILES_PER_SIDE, path
        assert len(m.objects) * 16 < world_map.MAX_OBJECTS, path


def test_the_largest_community_map_shape_loads(tmp_path):
    """robotarium2 (duckietown-world's largest gd1 map: 36 kB, 3,938 YAML nodes, 19 x 10 tiles,
    145 objects) rebuilt with its counts: it loads, well inside every limit."""
    rows = "\n".join("- [" + ", ".join(["asphalt"] * 19) + "]" for _ in range(10))
    objects = "\n".join(f"  sign{k}:\n    kind: sign_stop\n    place:\n      tile: [{k % 19}, {k % 10}]\n"
                        f"      relative: {{~SE2Transform: {{p: [0.1, -0.2], theta_deg: 90}}}}\n"
                        f"    height: 0.18\n    optional: false\n    static: true\n"
                        f"    tag: {{~TagInstance: {{tag_id: {k}, family: 36h11, size: 0.065}}}}"
                        for k in range(145))
    path = tmp_path / "robotarium_shape.yaml"
    path.write_text(HEADER + "tiles:\n" + rows + "\nobjects:\n" + objects + "\n")
    start = time.process_time()
    m = load_map(path)
    assert len(m.objects) == 145 and (m.width, m.height) == (19, 10)
    assert time.process_time() - start < SECOND
