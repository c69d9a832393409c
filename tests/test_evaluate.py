"""Driving metrics on scripted trajectories: spinning in place goes nowhere, the PD expert laps."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import driving.envs  # noqa: F401
from driving.experts import ExpertPolicy, LaneFollowingController
from driving.training.metrics import LaneMetrics
from driving.training.rollout import evaluate


def test_spinning_in_place_has_no_lane_distance():
    env = gym.make("duckdrive/LaneFollowing-v0", map="large_loop", max_episode_steps=200)
    spin = lambda obs: np.array([0.0, 0.6], np.float32)  # noqa: E731 - one wheel only
    # With wheels in [0, 1] a one-wheel spin also drifts; use [-1, 1] for a pure spin.
    env_pure = gym.make("duckdrive/LaneFollowing-v0", map="large_loop", max_episode_steps=200,
                        wheel_low=-1.0)
    pure = lambda obs: np.array([-0.5, 0.5], np.float32)  # noqa: E731
    res, _ = evaluate(env_pure, pure, episodes=2, seed=0)
    assert res["lane_distance_m"] == pytest.approx(0.0, abs=1e-6)
    assert res["net_displacement_per_step_m"] == pytest.approx(0.0, abs=1e-9)
    assert res["mean_abs_omega"] == pytest.approx(1.2 / 0.102 * 1.0, rel=1e-6)
    assert res["laps"] == 0 and res["tiles_visited"] == 1
    # The reward can still look fine while the robot goes nowhere: that is the point.
    res_one, _ = evaluate(env, spin, episodes=1, seed=0)
    assert res_one["laps"] == 0
    env.close()
    env_pure.close()


def test_pd_controller_completes_laps_and_stays_in_lane():
    env = gym.make("duckdrive/LaneFollowing-v0", map="loop", max_episode_steps=900)
    pol = ExpertPolicy(env, LaneFollowingController(speed=0.7))
    s, records = evaluate(env, pol, episodes=2, seed=1)
    assert s["success"] == 1.0 and all(r["clean_lane_distance_m"] > 20 for r in records)
    assert s["laps"] >= 2  # the 5 x 5 loop is about 5.5 m; 900 steps at 0.84 m/s is 25 m
    assert s["collided"] == 0 and s["off_road"] == 0
    assert s["mean_abs_lateral_m"] < 0.02
    assert s["lane_distance_m"] > 20
    assert s["net_displacement_per_step_m"] < s["path_length_m"] / 900
    # driving the lane's way, the net lane metres are the lane metres
    assert all(r["net_lane_distance_m"] == pytest.approx(r["lane_distance_m"], rel=1e-6)
               for r in records)
    env.close()


def test_out_and_back_over_most_of_the_loop_is_no_lap():
    """Driving out over more than half the loop's tiles, turning round and driving back into
    the start tile visits enough tiles and gains lane metres both ways (the lane pose follows
    the heading), but goes nowhere: no lap. The same drive continued round is one."""
    env = gym.make("duckdrive/LaneFollowing-v0", map="loop", max_episode_steps=2000)
    pol = ExpertPolicy(env, LaneFollowingController(speed=0.7))
    obs, first = env.reset(seed=1)
    need = env.unwrapped.map.drivable_tiles()
    infos, tiles = [], {first["tile"]}
    while len(tiles) < 0.75 * len(need) + 1:  # out over three quarters of the loop
        obs, _, term, trunc, info = env.step(pol(obs))
        assert not (term or trunc)
        infos.append(info)
        tiles.add(info["tile"])
    back = [{**info, "heading": info["heading"] + math.pi} for info in reversed(infos[:-1])]
    metrics = LaneMetrics()
    metrics.begin(env, first)
    for info in [*infos, *back, {**first, "heading": first["heading"] + math.pi}]:
        metrics.step(env, info)
    out_and_back = metrics.end(env, infos[-1], False)
    assert out_and_back["tiles_visited"] >= 0.75 * len(need)
    assert out_and_back["lane_distance_m"] > 3.0 and out_and_back["net_lane_distance_m"] < 0.3
    assert out_and_back["laps"] == 0 and out_and_back["success"] == 0
    # driven on round instead, the same start counts one lap when it comes back
    s, _ = evaluate(env, pol, episodes=1, seed=1)
    assert s["laps"] >= 1
    env.close()


def test_circles_gain_lane_metres_but_no_net_lane_metres():
    """The lane pose follows the heading, so each half of a circle counts as driving along
    one of the two lanes; net_lane_distance_m keeps the start's direction and cancels them."""
    env = gym.make("duckdrive/LaneFollowing-v0", map="large_loop", max_episode_steps=300)
    g = env.unwrapped.geometry
    (px, py), (tx, ty) = g.points[(4, 1)][0, 16], g.tangents[(4, 1)][0, 16]  # a straight tile
    pose = (float(px), float(py), math.atan2(ty, tx))
    results = {}
    for name, action in (("circle", [0.25, 0.5]), ("straight", [0.5, 0.5])):
        metrics = LaneMetrics()
        _, info = env.reset(seed=0, options={"pose": pose})
        metrics.begin(env, info)
        for _ in range(300):
            _, _, term, trunc, info = env.step(np.array(action, np.float32))
            metrics.step(env, info)
            if term or trunc:
                break
        results[name] = metrics.end(env, info, term)
        clean = 0.0 if term else results[name]["net_lane_distance_m"]
        assert results[name]["clean_net_lane_distance_m"] == clean
    circle, straight = results["circle"], results["straight"]
    assert circle["laps"] == 0 and circle["tiles_visited"] == 1 and circle["off_road"] == 0
    assert circle["lane_distance_m"] > 2.0  # about 1.5 circles of 0.15 m radius
    assert circle["net_lane_distance_m"] < 0.2 * circle["lane_distance_m"]
    assert straight["net_lane_distance_m"] == pytest.approx(straight["lane_distance_m"], rel=1e-6)
    assert straight["net_lane_distance_m"] > 1.0
    env.close()


def test_centred_metres_weigh_progress_by_nearness_to_the_lane_centre():
    env = gym.make("duckdrive/LaneFollowing-v0", map="loop", max_episode_steps=300)
    pol = ExpertPolicy(env, LaneFollowingController(speed=0.7))
    _, (record,) = evaluate(env, pol, episodes=1, seed=1)
    assert set(LaneMetrics.KEYS) <= set(record)  # KEYS names what end() returns
    assert set(record) - set(LaneMetrics.KEYS) <= {"seed", "episode_return", "episode_length",
                                                     "terminated", "truncated"} | {
        k for k in record if k.startswith("reward_terms/")}
    lane = record["clean_lane_distance_m"]
    # the expert drives within ~1 cm of the centre: nearly every metre counts
    assert 0.85 * lane < record["centred_lane_distance_m"] <= lane
    m = LaneMetrics()
    m.begin(env, {"x": 0.0, "y": 0.0, "tile": (0, 0)})
    for lateral in (0.0, 0.05, 0.2):  # 1 m each at the centre, half-way, outside the tolerance
        m.step(env, {"progress": 1.0, "x": 0.0, "y": 0.0, "omega": 0.0, "on_lane": True,
                     "lane_dist": lateral, "lane_angle": 0.0, "tile": (0, 0)})
    m.step(env, {"progress": 1.0, "x": 0.0, "y": 0.0, "omega": 0.0, "on_lane": False,
                 "tile": (0, 0)})
    end_info = {"collided": False, "off_road": False, "dt": 0.1}
    assert m.end(env, end_info, False)["centred_lane_distance_m"] == pytest.approx(1.5)
    assert m.end(env, end_info, True)["centred_lane_distance_m"] == 0.0
    env.close()


def test_fixed_start_poses_are_seeded():
    env = gym.make("duckdrive/LaneFollowing-v0", map="town")
    metrics = LaneMetrics()
    assert metrics.starts(env, 3, 7) == metrics.starts(env, 3, 7)
    assert metrics.starts(env, 3, 7) != metrics.starts(env, 3, 8)
    env.close()


@pytest.mark.parametrize("overrides, key", [
    (["env=goal_navigation", "policy=greedy"], "reached_goal"),
    (["env=pendulum", "policy=random"], "episode_return"),
])
def test_the_evaluate_command_composes_each_env_with_its_own_reward(tmp_path, overrides, key):
    # conf/evaluate.yaml once listed env before obs and reward: an env config's overrides of
    # them could not compose ("Could not override 'obs'").
    import json
    from pathlib import Path

    from hydra import compose, initialize_config_dir

    from driving.analysis.evaluation import evaluate_policy

    conf = Path(__file__).resolve().parents[1] / "conf"
    with initialize_config_dir(str(conf), version_base="1.3"):
        cfg = compose("evaluate", overrides=[*overrides, "episodes=1", "max_episode_steps=20",
                                             "video_episodes=0"])
    evaluate_policy(cfg, tmp_path)
    assert key in json.loads((tmp_path / "eval.json").read_text())["summary"]


def test_episode_video_writes_a_readable_gif_and_no_temporary(tmp_path):
    import imageio.v2 as imageio

    from driving.training.video import EpisodeVideo

    env = gym.make("duckdrive/LaneFollowing-v0", map="loop", observation="state",
                   render_mode="rgb_array", max_episode_steps=8)
    video = EpisodeVideo(tmp_path, fps=10, gif_frames=5, gif_scale=0.25, gif_every=1)
    try:
        evaluate(env, ExpertPolicy(env, LaneFollowingController()), 1, 0, video.begin)
    finally:
        video.close()
        env.close()
    frames = imageio.mimread(tmp_path / "episode_00.gif")
    assert len(frames) == 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["episode_00.gif", "episode_00.mp4"]


def test_a_video_closed_before_its_first_frame_leaves_nothing_and_raises_nothing(tmp_path):
    # an episode that fails before its first step: the finally's close() must not replace
    # the real error with a FileNotFoundError for the part file imageio never made
    from driving.training.video import H264File

    video = H264File(tmp_path / "episode_00.mp4", fps=10)
    video.close()
    assert list(tmp_path.iterdir()) == []


def test_an_episode_that_fails_part_way_leaves_no_video_under_its_name(tmp_path):
    # render_video and the report's GIF close with discard=True when an episode raises
    from driving.training.video import EpisodeVideo

    env = gym.make("duckdrive/LaneFollowing-v0", map="loop", observation="state",
                   render_mode="rgb_array", max_episode_steps=8)
    video = EpisodeVideo(tmp_path, fps=10, gif_frames=5, gif_scale=0.25, gif_every=1)
    _, info = env.reset(seed=0)
    on_step, _ = video.begin(0)
    for _ in range(3):  # part of an episode, then it fails
        _, reward, _, _, info = env.step(env.action_space.sample())
        on_step(env.unwrapped, info, reward, reward)
    assert any(p.name.endswith(".part.mp4") for p in tmp_path.iterdir())
    video.close(discard=True)
    video.close()  # the finally after it: nothing left to write
    env.close()
    assert list(tmp_path.iterdir()) == []
