"""Generated maps (driving/world/generate.py) and `duckdrive maps`: valid by construction over
hundreds of seeds, splits that share no seed and no road shape, seeded reproduction, and
the PD expert lapping them."""

from __future__ import annotations

import cv2
import gymnasium as gym
import numpy as np
import pytest

import driving.envs  # noqa: F401
from driving import cli
from driving.experts import ExpertPolicy, LaneFollowingController
from driving.training.rollout import evaluate
from driving.world.generate import (
    SPLITS,
    MapSpec,
    generate_map,
    lane_successors,
    layout_key,
    layout_split,
    load_named,
    parse_generated,
    split_of,
    to_yaml,
    validate,
)
from driving.world.map import load_map

TRAIN, TEST = SPLITS["train"][0], SPLITS["test"][0]


def road(data: dict) -> set[tuple[int, int]]:
    return {(i, j) for j, row in enumerate(data["tiles"]) for i, t in enumerate(row)
            if t.split("/")[0] not in ("grass", "floor")}


def kinds(data: dict) -> set[str]:
    return {t.split("/")[0] for row in data["tiles"] for t in row}


@pytest.mark.parametrize("intersections, seeds", [
    (False, list(range(TRAIN, TRAIN + 250)) + list(range(TEST, TEST + 100))),
    (True, list(range(TRAIN, TRAIN + 100)) + list(range(TEST, TEST + 50))),
])
def test_every_generated_map_loads_and_its_lanes_join_into_closed_cycles(intersections, seeds, tmp_path):
    for seed in seeds:
        data = generate_map(seed, intersections=intersections)
        m = validate(data, f"seed {seed}")  # strict load, connected, lanes join and close, objects off-road
        assert (kinds(data) & {"3way_left", "3way_right", "4way"} != set()) == intersections, seed
        assert all(not m.tile_at(o.x, o.y) or not m.tile(*m.tile_at(o.x, o.y)).drivable for o in m.objects)
        # the border row and column are scenery: the road never reaches the map's edge
        assert all(0 < i < m.width - 1 and 0 < j < m.height - 1 for i, j in road(data)), seed
    path = tmp_path / "last.yaml"
    path.write_text(to_yaml(data, "a comment line"))
    loaded = load_map(path, strict=True)
    assert [[t.kind for t in row] for row in loaded.tiles] == [[t.kind for t in row] for row in m.tiles]
    assert [(o.kind, o.x, o.y) for o in loaded.objects] == [(o.kind, o.x, o.y) for o in m.objects]


@pytest.mark.parametrize("seed", [TRAIN, TRAIN + 17, TEST + 3, TEST + 40])
def test_following_the_lane_of_a_loop_visits_every_tile_once_and_returns_to_the_start(seed):
    m = validate(generate_map(seed))
    successors = lane_successors(m)
    assert all(len(nxt) == 1 for nxt in successors.values())  # a loop: no choice anywhere
    start = node = next(iter(successors))
    tiles = []
    for _ in range(len(successors)):
        tiles.append(node[0])
        node = successors[node][0]
        if node == start:
            break
    assert node == start and sorted(tiles) == sorted((t.i, t.j) for t in m.drivable_tiles())


def test_a_lane_that_ends_at_grass_is_an_error():
    data = generate_map(TRAIN + 5, objects=False)
    (i, j) = sorted(road(data))[0]
    data["tiles"][j][i] = "grass"
    with pytest.raises(Exception, match="no lane of the next tile to join"):
        validate(data)


def test_shapes_vary_left_and_right_curves_s_bends_sizes_and_junction_kinds():
    sizes, s_bends, seen, objects = set(), 0, set(), set()
    for seed in range(TRAIN, TRAIN + 200):
        data = generate_map(seed)
        objects |= {o["kind"].split("_")[0] for o in data["objects"]}
        sizes.add((len(data["tiles"][0]), len(data["tiles"])))
        seen |= kinds(data)
        rows = data["tiles"]
        for row in rows:  # a left curve beside a right one, side by side
            for i, t in enumerate(row[:-1]):
                pair = {t.split("/")[0], row[i + 1].split("/")[0]}
                s_bends += pair == {"curve_left", "curve_right"}
    junction_kinds = set().union(*(kinds(generate_map(s, intersections=True)) for s in range(60)))
    assert {"straight", "curve_left", "curve_right"} <= seen and s_bends > 0
    assert len(sizes) >= 15 and len({len(road(generate_map(s))) for s in range(100)}) >= 8
    assert {"3way_left", "3way_right", "4way"} <= junction_kinds
    assert objects == {"duckie", "cone", "tree", "house", "sign"}


def test_train_and_test_share_no_seed_and_no_road_shape():
    (a, b), (c, d) = SPLITS["train"], SPLITS["test"]
    assert b <= c or d <= a
    assert split_of(a) == "train" and split_of(b - 1) == "train" and split_of(c) == "test"
    with pytest.raises(ValueError, match="in no split"):
        generate_map(d)
    rng = np.random.default_rng(0)
    assert all(c <= MapSpec("test").seed(rng) < d for _ in range(100))
    train = {layout_key(road(generate_map(s, objects=False))) for s in range(TRAIN, TRAIN + 300)}
    test = {layout_key(road(generate_map(s, objects=False))) for s in range(TEST, TEST + 100)}
    assert train and test and not train & test
    assert {layout_split(road(generate_map(s))) for s in range(TEST, TEST + 20)} == {"test"}


def test_a_shape_turned_mirrored_or_shifted_has_the_same_layout_key():
    cells = road(generate_map(TRAIN + 11))
    turned = {(j, -i) for i, j in cells}
    mirrored = {(-i + 3, j + 7) for i, j in cells}
    assert layout_key(turned) == layout_key(mirrored) == layout_key(cells)
    ring_3x3 = {(i, j) for i in range(3) for j in range(3)} - {(1, 1)}
    ring_3x4 = {(i, j) for i in range(3) for j in range(4)} - {(1, 1), (1, 2)}
    assert layout_key(ring_3x3) != layout_key(ring_3x4)


def test_the_same_seed_gives_the_same_yaml_and_other_seeds_differ():
    assert to_yaml(generate_map(TEST + 7)) == to_yaml(generate_map(TEST + 7))
    yamls = {to_yaml(generate_map(s)) for s in range(TRAIN, TRAIN + 50)}
    assert len(yamls) == 50


def test_spec_draws_reproduce_from_the_env_rng_and_names_round_trip():
    spec = MapSpec("test", width=(7, 9), height=(8, 10), intersections=True, objects=False)
    a = [spec.draw(np.random.default_rng(3)) for _ in range(2)]
    assert a[0].name == a[1].name and a[0].tiles == a[1].tiles
    assert 7 <= a[0].width <= 9 and 8 <= a[0].height <= 10 and not a[0].objects
    rng = np.random.default_rng(3)
    assert len({spec.draw(rng).name for _ in range(5)}) == 5
    assert parse_generated(a[0].name) == (spec, int(a[0].name.split(":")[1].split("+")[0]))
    assert load_named(a[0].name).tiles == a[0].tiles
    assert parse_generated("loop") is None and load_named("loop").name == "loop"
    with pytest.raises(ValueError, match="not in the train split"):
        parse_generated(f"train:{TEST}")
    with pytest.raises(ValueError, match="for intersections"):
        MapSpec(width=(5, 9), intersections=True)
    with pytest.raises(ValueError, match="split 'val'"):
        MapSpec("val")


def lap_env(data: dict, tmp_path, name: str):
    path = tmp_path / f"{name}.yaml"
    path.write_text(to_yaml(data))
    n = sum(1 for _ in road(data))
    # 2.5 laps' time at the expert's 0.84 m/s
    steps = int(2.5 * n * data["tile_size"] / 0.84 * 30) + 100
    return gym.make("duckdrive/LaneFollowing-v0", map=str(path), observation="state",
                    max_episode_steps=steps)


@pytest.mark.parametrize("seed", [TRAIN + 1, TRAIN + 2, TRAIN + 3, TEST, TEST + 1, TEST + 2])
def test_pd_expert_laps_generated_loops(seed, tmp_path):
    env = lap_env(generate_map(seed), tmp_path, f"m{seed}")
    summary, records = evaluate(env, ExpertPolicy(env, LaneFollowingController(speed=0.7)), 1, seed)
    env.close()
    assert summary["success"] == 1.0 and summary["laps"] >= 1, records
    assert summary["collided"] == 0 and summary["off_road"] == 0
    assert summary["mean_abs_lateral_m"] < 0.02


@pytest.mark.parametrize("seed", [TRAIN + 4, TEST + 5])
def test_pd_expert_drives_generated_junction_maps_without_leaving_the_road(seed, tmp_path):
    data = generate_map(seed, intersections=True)
    env = lap_env(data, tmp_path, f"j{seed}")
    summary, records = evaluate(env, ExpertPolicy(env, LaneFollowingController(speed=0.7)), 1, seed)
    env.close()
    assert summary["collided"] == 0 and summary["off_road"] == 0, records
    # the whole episode in the lane's direction: 2.5 laps' time at 0.84 m/s is over 2 laps' metres
    assert summary["net_lane_distance_m"] > 2 * len(road(data)) * data["tile_size"]


def test_maps_command_lists_shows_and_generates(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["maps", "list"]) == 0
    listed = capsys.readouterr().out
    assert "large_loop" in listed and f"{TEST:,}" in listed
    for name in ("test:1000004+junctions", "loop"):
        assert cli.main(["maps", "show", f"map={name}", f"out={tmp_path / 'png'}", "px_per_tile=40"]) == 0
    image = cv2.imread(str(tmp_path / "png" / "test_1000004+junctions.png"))
    m = load_named("test:1000004+junctions")
    assert image.shape[:2] == (round((m.height + 0.5) * 40), round((m.width + 0.5) * 40))
    assert cli.main(["maps", "generate", "split=test", "count=3", f"out={tmp_path / 'gen'}"]) == 0
    written = sorted((tmp_path / "gen").glob("*.yaml"))
    assert [p.name for p in written] == [f"test_{TEST + k}.yaml" for k in range(3)]
    assert load_map(written[1]).tiles == load_named(f"test:{TEST + 1}").tiles
    assert not list((tmp_path / "gen").glob("*.log"))
