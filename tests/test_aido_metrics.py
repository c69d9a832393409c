"""AIDO lane following's metrics in the eval schema (LaneMetrics): hand-worked trajectories fed
to the metric object, success per kind of map on the shipped maps, and the baselines."""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import driving.envs  # noqa: F401
from driving.experts import DriveStraight, ExpertPolicy, LaneFollowingController, RandomActions
from driving.training.metrics import TOWN_SUCCESS_M, LaneMetrics, map_kind
from driving.training.rollout import evaluate
from driving.world.lanes import geometry
from driving.world.map import load_map

DT = 1.0 / 30.0
STEP = 0.02  # metres per step of the hand-worked drives
STRAIGHT = load_map("straight")  # one column of straight/N tiles, 8 tiles (4.68 m) long
LANE_X = 1.7 * STRAIGHT.tile_size  # the north-bound right-lane centre: 0.2 tile east of the road's
NORTH = math.pi / 2


def world(map_) -> SimpleNamespace:
    """What LaneMetrics reads of an env: env.unwrapped.map and .geometry (no pybullet)."""
    return SimpleNamespace(unwrapped=SimpleNamespace(map=map_, geometry=geometry(map_)))


def info_at(env, pose, prev=None) -> dict:
    """The env's info for the robot at pose (x, y, heading), after a step from prev (as
    LaneFollowingEnv.step fills it: the lane pose of the lane the robot faces)."""
    g, (x, y, h) = env.unwrapped.geometry, pose
    lp, on_road = g.pose_and_road((x, y), h)
    progress = 0.0
    if lp is not None and prev is not None:
        progress = (x - prev[0]) * lp.tangent[0] + (y - prev[1]) * lp.tangent[1]
    return {"x": x, "y": y, "heading": h, "tile": env.unwrapped.map.tile_at(x, y),
            "progress": progress, "omega": 0.0, "on_lane": lp is not None,
            "lane_dist": lp.dist if lp else 0.0, "lane_angle": lp.angle if lp else 0.0,
            "collided": False, "off_road": not on_road, "dt": DT}


def run(poses, map_=STRAIGHT, terminated: bool | None = None) -> dict[str, float]:
    """LaneMetrics of the episode that starts at poses[0] and steps through the rest; it ends
    terminated where the last pose is off the road (as the env ends it) unless told."""
    env = world(map_)
    metrics = LaneMetrics()
    metrics.begin(env, info_at(env, poses[0]))
    info = None
    for prev, pose in zip(poses, poses[1:], strict=False):
        info = info_at(env, pose, prev)
        metrics.step(env, info)
    return metrics.end(env, info, info["off_road"] if terminated is None else terminated)


def north(y0: float, n: int, lateral: float = 0.0, step: float = STEP):
    """n + 1 poses heading north from y0, `lateral` metres left of the lane centre."""
    return [(LANE_X - lateral, y0 + k * step, NORTH) for k in range(n + 1)]


def test_a_drive_along_the_lane_scores_its_length_and_offset():
    r = run(north(1.0, 100, lateral=0.03))
    assert r["driven_lanedir_consec_m"] == pytest.approx(100 * STEP)
    assert r["deviation_center_line_m"] == pytest.approx(0.03)
    assert r["in_drivable_lane_s"] == 0.0
    assert r["survival_time_s"] == pytest.approx(100 * DT)
    assert r["success"] == 0.0  # an open road: the end is not reached


def test_time_past_the_centre_line_is_outside_the_lane_and_breaks_the_stretch():
    # 50 steps 5 cm left of the centre, 30 over the centre line (0.2 tile = 0.117 m), 20 back
    lateral = [0.05] * 50 + [0.16] * 30 + [0.05] * 20
    poses = [(LANE_X - 0.05, 1.0, NORTH)] + [
        (LANE_X - d, 1.0 + (k + 1) * STEP, NORTH) for k, d in enumerate(lateral)]
    r = run(poses)
    assert r["in_drivable_lane_s"] == pytest.approx(30 * DT)
    assert r["driven_lanedir_consec_m"] == pytest.approx(50 * STEP)  # the longer stretch
    assert r["deviation_center_line_m"] == pytest.approx((70 * 0.05 + 30 * 0.16) / 100)


def u_turn(pose, steps: int = 18):
    """Poses turning on the spot through 180 degrees, counter-clockwise."""
    x, y, h = pose
    return [(x, y, h + math.pi * (k + 1) / steps) for k in range(steps)]


def test_a_u_turn_and_the_drive_back_earn_no_lane_direction_progress():
    out = north(1.0, 50)
    back = [(LANE_X, out[-1][1] - (k + 1) * STEP, -NORTH) for k in range(75)]
    r = run(out + u_turn(out[-1]) + back)
    # the heading-following lane metres count both ways, the net ones cancel them
    assert r["lane_distance_m"] == pytest.approx(125 * STEP)
    assert r["net_lane_distance_m"] == pytest.approx(25 * STEP)
    assert r["driven_lanedir_consec_m"] == pytest.approx(50 * STEP)  # the drive out alone
    assert r["in_drivable_lane_s"] >= 75 * DT
    # turned round at the start, the whole drive is against the lane: nothing
    start = (LANE_X, 3.0, NORTH)
    back = [(LANE_X, 3.0 - (k + 1) * STEP, -NORTH) for k in range(75)]
    r = run([start, *u_turn(start), *back])
    assert r["lane_distance_m"] == pytest.approx(75 * STEP)
    assert r["driven_lanedir_consec_m"] == pytest.approx(0.0, abs=1e-9)


def test_circles_earn_at_most_their_diameter_however_many():
    radius, per_circle = 0.08, 36
    centre = (LANE_X, 2.0)
    poses = []
    for k in range(3 * per_circle + 1):
        phi = -math.pi / 2 + 2 * math.pi * k / per_circle  # from the bottom, counter-clockwise
        poses.append((centre[0] + radius * math.cos(phi), centre[1] + radius * math.sin(phi),
                      phi + math.pi / 2))
    r = run(poses)
    assert r["lane_distance_m"] > 3 * 3 * radius  # each half circle counts along one lane
    assert r["net_lane_distance_m"] == pytest.approx(0.0, abs=1e-9)
    assert 0.0 < r["driven_lanedir_consec_m"] <= 2 * radius + 1e-9
    assert r["in_drivable_lane_s"] == pytest.approx(0.5 * 3 * per_circle * DT, abs=2 * DT)


def test_back_and_forth_in_the_lane_earns_the_forward_stretch_once():
    fwd = north(1.0, 50)
    rev = [(LANE_X, fwd[-1][1] - (k + 1) * STEP, NORTH) for k in range(50)]  # reversing
    again = [(LANE_X, rev[-1][1] + (k + 1) * STEP, NORTH) for k in range(50)]
    r = run(fwd + rev + again)
    assert r["driven_lanedir_consec_m"] == pytest.approx(50 * STEP)
    assert r["in_drivable_lane_s"] == 0.0


def test_an_open_road_succeeds_where_its_end_is_reached_in_the_lane():
    top = STRAIGHT.height * STRAIGHT.tile_size
    to_end = north(top - 1.01, 51)  # the last pose 1 cm past the road's north end
    assert to_end[-2][1] < top < to_end[-1][1]
    reached = run(to_end)
    assert reached["success"] == 1.0 and reached["off_road"] == 1.0  # the end leaves the road
    # the same end reached after a stretch over the centre line: no success
    detour = [(x - (0.16 if 10 <= k < 20 else 0.0), y, h) for k, (x, y, h) in enumerate(to_end)]
    assert run(detour)["success"] == 0.0
    # reversing out of the start's end of the road is no end reached
    back = [(LANE_X, 0.51 - k * STEP, NORTH) for k in range(27)]
    assert back[-2][1] > 0.0 > back[-1][1]
    assert run(back)["success"] == 0.0


@pytest.mark.parametrize("name, kind", [("loop", "loop"), ("large_loop", "loop"),
                                        ("loop_obstacles", "loop"), ("straight", "open"),
                                        ("zigzag", "open"), ("town", "town")])
def test_the_kind_of_map_comes_from_its_tiles(name, kind):
    assert map_kind(geometry(load_map(name))) == kind


@functools.cache  # the same drive serves several tests (each costs seconds)
def expert_run(name: str, steps: int, speed: float = 0.5, seed: int = 1000000):
    env = gym.make("duckdrive/LaneFollowing-v0", map=name, max_episode_steps=steps,
                   observation="state")
    try:
        return evaluate(env, ExpertPolicy(env, LaneFollowingController(speed=speed)), 3, seed)
    finally:
        env.close()


@pytest.mark.parametrize("name", ["loop", "large_loop", "straight", "zigzag", "town"])
def test_the_pd_expert_succeeds_on_every_kind_of_shipped_map(name):
    summary, records = expert_run(name, 1000)
    assert summary["success"] == 1.0
    for r in records:  # lane metres and lane-direction metres agree for a clean drive
        assert r["driven_lanedir_consec_m"] == pytest.approx(r["lane_distance_m"], rel=0.02)
        assert r["deviation_center_line_m"] < 0.01
        # never out of the lane, junctions included; an open road's exit is the step past its end
        assert r["in_drivable_lane_s"] == pytest.approx(DT * r["terminated"])


def test_a_lap_that_leaves_the_lane_is_no_success():
    env = gym.make("duckdrive/LaneFollowing-v0", map="loop", max_episode_steps=400,
                   observation="state")
    policy = ExpertPolicy(env, LaneFollowingController(speed=0.5))
    obs, first = env.reset(seed=1)
    infos = []
    for _ in range(400):
        obs, _, term, trunc, info = env.step(policy(obs))
        infos.append(info)
        if term or trunc:
            break

    def score(infos) -> dict[str, float]:
        m = LaneMetrics()
        m.begin(env, first)
        for info in infos:
            m.step(env, info)
        return m.end(env, infos[-1], False)

    clean = score(infos)
    assert clean["laps"] >= 1.0 and clean["success"] == 1.0
    # 5 steps in every 100 (2 m, under half the 4.9 m loop) over the centre line: every lap
    # leaves the lane
    out = [k for k in range(len(infos)) if k % 100 >= 95]
    dirty = score([{**info, "lane_dist": 0.16} if k in out else info
                   for k, info in enumerate(infos)])
    assert dirty["laps"] == clean["laps"] and dirty["success"] == 0.0
    assert dirty["in_drivable_lane_s"] == pytest.approx(len(out) * infos[0]["dt"])
    env.close()


def test_a_town_succeeds_by_lane_direction_metres_not_laps():
    long, _ = expert_run("town", 1000)
    assert long["success"] == 1.0 and long["driven_lanedir_consec_m"] >= TOWN_SUCCESS_M
    short, _ = expert_run("town", 300)  # 10 s at 0.6 m/s: 6 m, short of TOWN_SUCCESS_M
    assert short["terminated"] == 0.0 and short["success"] == 0.0


@pytest.mark.parametrize("baseline", [DriveStraight(0.5), RandomActions(0)],
                         ids=["straight", "random"])
def test_the_baselines_do_not_succeed_on_large_loop(baseline):
    env = gym.make("duckdrive/LaneFollowing-v0", map="large_loop", max_episode_steps=1000,
                   observation="state")
    summary, _ = evaluate(env, ExpertPolicy(env, baseline), 5, 1000000)
    env.close()
    expert, _ = expert_run("large_loop", 1000)
    assert summary["success"] == 0.0 and expert["success"] == 1.0
    assert summary["driven_lanedir_consec_m"] < 0.1 * expert["driven_lanedir_consec_m"]
    assert summary["survival_time_s"] < 0.2 * expert["survival_time_s"]


def test_the_straight_policy_drives_both_wheels_at_one_speed():
    for kwargs in ({}, {"wheel_low": -1.0}, {"action_mode": "velocity_steering"}):
        env = gym.make("duckdrive/LaneFollowing-v0", map="straight", observation="state", **kwargs)
        env.reset(seed=0)
        policy = ExpertPolicy(env, DriveStraight(0.5))
        _, _, _, _, info = env.step(policy(None))
        assert info["wheels"][0] == pytest.approx(0.5) and info["wheels"][1] == pytest.approx(0.5)
        assert info["omega"] == pytest.approx(0.0, abs=1e-9)
        env.close()


def test_the_evaluate_command_runs_the_straight_baseline(tmp_path):
    from hydra import compose, initialize_config_dir

    from driving.analysis.evaluation import evaluate_policy

    conf = Path(__file__).resolve().parents[1] / "conf"
    with initialize_config_dir(str(conf), version_base="1.3"):
        cfg = compose("evaluate", overrides=["policy=straight", "map=large_loop", "episodes=2",
                                             "max_episode_steps=200", "video_episodes=0"])
    evaluate_policy(cfg, tmp_path)
    result = json.loads((tmp_path / "eval.json").read_text())
    assert result["name"] == "straight" and result["summary"]["success"] == 0.0
    assert {"driven_lanedir_consec_m", "deviation_center_line_m", "in_drivable_lane_s",
            "survival_time_s"} <= set(result["summary"])
    np.testing.assert_array_less([e["survival_time_s"] for e in result["episodes"]], 200 / 30)
