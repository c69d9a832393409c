"""Maps per episode: env.kwargs.map as one map, a list or a generator spec, drawn at each reset
from the env's seeded np_random; the world after a switch is the new map's."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import driving.envs  # noqa: F401
from driving.envs.lane_following import LaneFollowingEnv
from driving.sim.client import SharedClient

ENV_ID = "duckdrive/LaneFollowing-v0"
MAPS = ["loop", "large_loop", "zigzag", "town"]
TINY = {"backend": "tiny"}


def lane_env(map, **kwargs) -> LaneFollowingEnv:  # noqa: A002 - the field's name
    return LaneFollowingEnv(map=map, render=TINY, obs_height=30, obs_width=40, **kwargs)


def drawn(env: LaneFollowingEnv, seed: int, resets: int) -> list[str]:
    env.reset(seed=seed)
    names = [env.map.name]
    for _ in range(resets - 1):
        env.reset()
        names.append(env.map.name)
    return names


def test_seeded_resets_draw_the_same_maps_and_other_seeds_other_maps():
    a, b = lane_env(MAPS), lane_env(MAPS)
    first = drawn(a, 7, 12)
    assert drawn(b, 7, 12) == first
    assert len(set(first)) > 1
    assert any(drawn(b, seed, 12) != first for seed in (0, 1, 2))
    a.close()
    b.close()


def test_one_map_in_a_list_is_that_map_and_draws_nothing_from_the_stream():
    single, listed = lane_env("loop"), lane_env(["loop"])
    for env in (single, listed):
        env.reset(seed=3)
    assert (single.state.x, single.state.y, single.state.heading) == \
        (listed.state.x, listed.state.y, listed.state.heading)
    assert single.np_random.random() == listed.np_random.random()
    single.close()
    listed.close()


def test_a_generator_spec_draws_maps_of_its_split_and_size_reproducibly():
    env = lane_env({"split": "test", "size": [6, 6]})
    names = drawn(env, 0, 3)
    assert all(n.startswith("test:") for n in names) and len(set(names)) == 3
    assert (env.map.width, env.map.height) == (6, 6)
    assert drawn(env, 0, 3) == names
    env.close()


def test_after_a_switch_lane_pose_progress_and_pixels_are_the_new_maps():
    env = lane_env(["loop", "large_loop"])
    seed = next(s for s in range(50) if drawn(env, s, 2) == ["loop", "large_loop"])
    env.reset(seed=seed)
    obs, info = env.reset()
    assert env.map.name == "large_loop"
    lp = env.lane_pose()
    assert lp is not None and lp.progress == 0.0 and info["lane_progress_total"] == 0.0
    assert env.geometry.on_road((env.state.x, env.state.y))
    fresh = lane_env("large_loop")
    fresh.reset(seed=0)
    pose = (env.state.x, env.state.y, env.state.heading)
    assert np.array_equal(fresh.teleport(*pose), obs)  # the switched scene draws the new map
    x0, y0 = env.state.x, env.state.y
    _, _, terminated, _, info = env.step(np.array([0.5, 0.5], np.float32))
    fresh_lp = fresh.geometry.lane_pose((env.state.x, env.state.y), env.state.heading)
    moved = math.hypot(env.state.x - x0, env.state.y - y0)
    assert not terminated and 0.0 < info["lane_progress_total"] <= moved + 1e-9
    assert info["lane_dist"] == pytest.approx(fresh_lp.dist)
    fresh.close()
    env.close()


def test_reset_options_name_the_episodes_map_and_the_next_reset_draws_again():
    env = lane_env("loop")
    env.reset(seed=0, options={"map": "town"})
    assert env.map.name == "town" and env.geometry.on_road((env.state.x, env.state.y))
    env.reset()
    assert env.map.name == "loop"
    env.close()


def test_resets_across_maps_build_no_body_after_every_map_was_shown():
    env = lane_env(MAPS)
    for k in range(len(MAPS)):
        env.reset(seed=0, options={"map": MAPS[k]})
    bodies = SharedClient.client.getNumBodies()
    env.reset(seed=1)
    for _ in range(30):
        env.reset()
    assert SharedClient.client.getNumBodies() == bodies
    env.close()


def test_each_vector_worker_draws_its_own_stream_and_seeds_reproduce():
    def names(vec) -> list[tuple[str, ...]]:
        vec.reset(seed=11)
        out = [tuple(m.name for m in vec.get_attr("map"))]
        for _ in range(3):
            vec.reset()
            out.append(tuple(m.name for m in vec.get_attr("map")))
        return out

    kwargs = dict(map=MAPS, render=TINY, obs_height=30, obs_width=40)
    vec = gym.make_vec(ENV_ID, 2, vectorization_mode="async",
                       vector_kwargs={"context": "spawn"}, **kwargs)
    try:
        first = names(vec)
        assert names(vec) == first
        assert any(a != b for a, b in first)  # worker 1 is seeded 12, not 11
    finally:
        vec.close()


@pytest.mark.parametrize("value, message", [
    ([], "env.map: an empty list"),
    ({"split": "train", "colour": "red"}, r"env.map: unknown generator field\(s\) \['colour'\]"),
    ({"split": "valid"}, "split 'valid'"),
    (3, "env.map: a map name, a path, a list of them or a generator spec"),
])
def test_a_bad_map_source_is_an_error_naming_env_map(value, message):
    with pytest.raises(ValueError, match=message):
        lane_env(value)


def test_a_start_tile_belongs_to_one_map_not_to_maps_per_episode():
    with pytest.raises(ValueError, match="env.start_tile"):
        lane_env(["loop", "town"], start_tile=(1, 1))


def test_an_evaluation_on_maps_drawn_per_episode_starts_on_each_episodes_map():
    """Evaluation starts for a maps-per-episode env: each episode's map and pose come from its
    reset seed (a pose drawn on the env's first map was off the road of the next one)."""
    from driving.experts import ExpertPolicy, LaneFollowingController
    from driving.training.rollout import evaluate

    def run():
        env = gym.make("duckdrive/LaneFollowing-v0", map={"split": "train"}, observation="state",
                       max_episode_steps=60)
        try:
            return evaluate(env, ExpertPolicy(env, LaneFollowingController()), 3, 1_000_000)[1]
        finally:
            env.close()

    first, again = run(), run()
    assert [r["episode_return"] for r in first] == [r["episode_return"] for r in again]
    assert all(r["terminated"] == 0.0 for r in first)
