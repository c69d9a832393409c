"""LaneFollowingEnv: Gymnasium contract, determinism, episode ends, rendering, the PD expert."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import driving.envs  # noqa: F401
from driving.experts import LaneFollowingController
from driving.sim import scene as scene_mod

ENV_ID = "duckdrive/LaneFollowing-v0"


@pytest.fixture(scope="module")
def env():
    e = gym.make(ENV_ID, map="loop")
    yield e
    e.close()


def test_check_env_passes():
    e = gym.make(ENV_ID, map="loop")
    check_env(e.unwrapped, skip_render_check=True)
    e.close()


def test_spaces_and_info(env):
    obs, info = env.reset(seed=3)
    assert env.observation_space == gym.spaces.Box(0, 255, (120, 160, 3), np.uint8)
    assert obs.shape == (120, 160, 3) and obs.dtype == np.uint8
    obs, r, term, trunc, info = env.step(np.array([0.3, 0.3], np.float32))
    for key in ("x", "y", "heading", "v", "omega", "lane_dist", "lane_dot_dir", "tile",
                "collided", "off_road", "proximity_penalty", "reward_terms"):
        assert key in info
    assert info["v"] == pytest.approx(0.3 * 1.2)
    assert sum(info["reward_terms"].values()) == pytest.approx(r)


def test_same_seed_same_rollout():
    def rollout():
        e = gym.make(ENV_ID, map="town")
        obs, _ = e.reset(seed=11)
        frames, rng = [obs], np.random.default_rng(0)
        for _ in range(20):
            obs, *_ = e.step(rng.uniform(0, 1, 2).astype(np.float32))
            frames.append(obs)
        e.close()
        return np.stack(frames)

    a, b = rollout(), rollout()
    assert np.array_equal(a, b)


def test_time_limit_truncates_at_500():
    e = gym.make(ENV_ID, map="loop", wheel_low=0.0)  # wheels at 0 stand still
    e.reset(seed=0)
    still = np.zeros(2, np.float32)
    for k in range(500):  # noqa: B007 - read after the loop
        _, _, term, trunc, _ = e.step(still)
        assert not term
        if trunc:
            break
    assert trunc and k == 499
    e.close()


def test_off_road_terminates():
    e = gym.make(ENV_ID, map="straight", reward="lane")  # the paper's: -1000 replaces the step
    m = e.unwrapped.map
    x, y = m.tile_center(1, 4)
    e.reset(seed=0, options={"pose": (x, y, 0.0)})  # facing east, towards the grass
    for _ in range(100):
        _, r, term, trunc, info = e.step(np.array([1.0, 1.0], np.float32))
        if term:
            break
    assert term and info["off_road"] and not info["collided"]
    assert r == pytest.approx(-1000.0)
    e.close()


def test_collision_terminates():
    e = gym.make(ENV_ID, map="loop_obstacles")
    duck = next(o for o in e.unwrapped.map.objects if o.name == "duckie_north")
    # 30 cm east of the duckie, facing it (west), on its lane.
    e.reset(seed=0, options={"pose": (duck.x + 0.3, duck.y, math.pi)})
    prox = []
    for _ in range(60):
        _, _, term, _, info = e.step(np.array([0.5, 0.5], np.float32))
        prox.append(info["proximity_penalty"])
        if term:
            break
    assert term and info["collided"]
    assert min(prox) < 0.0  # the proximity penalty grew before the hit
    e.close()


def test_a_large_object_collides_wherever_its_footprint_is_touched():
    """A house 0.75 m across: the robot touches it with its axle point up to about 0.55 m
    from the house's centre (a fixed 0.5 m cut-off let it drive through the corners)."""
    from driving.sim.collision import boxes_overlap
    from driving.sim.robot import footprint_corners
    from driving.world.map import parse_map

    house = parse_map({"tile_size": 0.585, "tiles": [["grass", "straight/N", "grass"]] * 6,
                       "objects": [{"kind": "house", "pos": [1.5, 3.0], "rotate": 30,
                                    "height": 0.5}]})
    e = gym.make(ENV_ID, map=house, observation="state")
    env = e.unwrapped
    (box,), (hx, hy) = env._obj_boxes, env._obj_centres[0]
    robot = env.robot
    rng = np.random.default_rng(0)
    touched_far = 0
    for _ in range(3000):
        x, y, heading = hx + rng.uniform(-0.9, 0.9), hy + rng.uniform(-0.9, 0.9), rng.uniform(-4, 4)
        corners = np.array(footprint_corners(x, y, heading, robot.length, robot.width,
                                             robot.footprint_offset))
        touches = boxes_overlap(corners, box)
        assert env._collides(x, y, heading) == touches, (x - hx, y - hy, heading)
        touched_far += touches and math.hypot(x - hx, y - hy) > 0.5
    assert touched_far > 0  # the poses a 0.5 m cut-off missed were among them
    e.close()


def test_action_modes_and_bad_config():
    e = gym.make(ENV_ID, map="loop", action_mode="velocity_steering")
    assert e.action_space.low.tolist() == [0.0, -1.0]
    e.reset(seed=0)
    _, _, _, _, info = e.step(np.array([0.5, 1.0], np.float32))
    assert info["omega"] == pytest.approx(6.0) and info["v"] == pytest.approx(0.6)
    e.close()
    with pytest.raises(ValueError, match="env.action_mode"):
        gym.make(ENV_ID, action_mode="torque")
    with pytest.raises(ValueError, match=r"env.wheel_low/wheel_high \(0.25, 0.75\) bound"):
        gym.make(ENV_ID, action_mode="velocity_steering", wheel_low=0.25, wheel_high=0.75)
    with pytest.raises(ValueError, match=r"env.render: unknown field\(s\) \['backnd'\]"):
        gym.make(ENV_ID, render={"backnd": "egl"})
    with pytest.raises(ValueError, match="render.backend"):
        gym.make(ENV_ID, render={"backend": "opengl"})


def test_pd_controller_drives_a_lap_of_the_large_loop():
    e = gym.make(ENV_ID, map="large_loop", max_episode_steps=1500)
    m = e.unwrapped.map
    x, y = m.tile_center(1, 3)
    start = (x - 0.2 * m.tile_size, y, -math.pi / 2)  # right lane of straight/S, heading south
    e.reset(seed=0, options={"pose": start})
    ctrl = LaneFollowingController(speed=0.7)
    tiles, dists, lap = [], [], False
    for _ in range(1500):
        _, _, term, trunc, info = e.step(ctrl.act(e))
        assert not term, info
        dists.append(abs(info["lane_dist"]))
        if not tiles or tiles[-1] != info["tile"]:
            tiles.append(info["tile"])
        if len(set(tiles)) == len(m.drivable_tiles()) and info["tile"] == (1, 3) and len(tiles) > 2:
            lap = True
            break
    assert lap, tiles
    assert max(dists) < 0.06  # never near the lane edge (0.117 m)
    e.close()


@pytest.mark.parametrize("backend", ["egl", "tiny"])
def test_camera_sees_the_road_where_it_is(backend):
    """Asphalt below the horizon ahead, a white edge line to the right, sky on top."""
    e = gym.make(ENV_ID, map="large_loop", render={"backend": backend})
    assert e.unwrapped.scene.backend == backend  # no silent fallback: the egl case is EGL
    m = e.unwrapped.map
    x, y = m.tile_center(3, 5)  # bottom straight/E
    obs, _ = e.reset(seed=0, options={"pose": (x - 0.1, y - 0.2 * m.tile_size, 0.0)})
    bottom = obs[100:120, 60:100].reshape(-1, 3).mean(0)
    assert bottom.max() < 90 and abs(bottom[0] - bottom[2]) < 20  # grey asphalt, not floor or grass
    right = obs[95:120, 150:160].reshape(-1, 3).mean(0)
    assert right.min() > 120  # the white edge line on the right (EGL blurs it)
    sky = obs[0:10].reshape(-1, 3).mean(0)
    assert sky[2] > 200 and sky[0] < 150
    e.close()


def test_backends_look_alike():
    imgs = []
    for backend in ("egl", "tiny"):
        e = gym.make(ENV_ID, map="large_loop", render={"backend": backend})
        assert e.unwrapped.scene.backend == backend  # tiny against tiny would pass at 0
        obs, _ = e.reset(seed=5)
        imgs.append(obs.astype(np.float32))
        e.close()
    assert np.abs(imgs[0] - imgs[1]).mean() < 25


def test_no_egl_fails_clearly_or_falls_back(monkeypatch, caplog):
    monkeypatch.setattr(scene_mod, "_EGL_STATUS", {"result": "failed", "why": "no EGL device"})
    with pytest.raises(RuntimeError, match="EGL renderer could not load .*no EGL device"):
        scene_mod.resolve_backend("egl", "none")
    with caplog.at_level("WARNING"):
        assert scene_mod.resolve_backend("egl", "tiny") == "tiny"
        assert scene_mod.resolve_backend("egl", "tiny") == "tiny"
    assert sum("Falling back to TinyRenderer" in r.message for r in caplog.records) == 1


def test_render_rgb_array_and_reset_keeps_scene():
    e = gym.make(ENV_ID, map="town", render_mode="rgb_array")
    e.reset(seed=0)
    scene = e.unwrapped.scene
    bodies = scene.client.getNumBodies()
    frame = e.render()
    assert frame.ndim == 3 and frame.shape[0] == 240 and frame.dtype == np.uint8
    for s in range(3):
        e.reset(seed=s)
    assert e.unwrapped.scene is scene and scene.client.getNumBodies() == bodies
    e.close()


def test_async_vector_env_with_two_envs():
    # spawn, not fork: a child forked from a process that holds an EGL context
    # (every test above) inherits its locks and can hang.
    # "module:id" makes gymnasium import the registering module in the worker.
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("driving.envs:" + ENV_ID, map="loop")] * 2,
                                     context="spawn")
    obs, _ = envs.reset(seed=[0, 1])
    assert obs.shape == (2, 120, 160, 3)
    obs, r, term, trunc, _ = envs.step(np.full((2, 2), 0.3, np.float32))
    assert obs.shape == (2, 120, 160, 3) and r.shape == (2,)
    envs.close()


def test_other_observation_size():
    e = gym.make(ENV_ID, map="loop", obs_height=60, obs_width=80)
    obs, _ = e.reset(seed=0)
    assert obs.shape == (60, 80, 3)
    e.close()


def test_envs_in_one_process_do_not_blank_each_other():
    """Dropping one EGL env must not blank another (the GL context is per process)."""
    a = gym.make(ENV_ID, map="loop")
    a.reset(seed=0)
    b = gym.make(ENV_ID, map="town")
    ref, _ = b.reset(seed=0)
    a.close()
    del a
    obs, _ = b.reset(seed=0)
    assert obs.mean() > 50 and np.abs(obs.astype(int) - ref).mean() < 1.0
    b.close()


def test_the_step_state_reports_the_episode_limit_the_config_set():
    """The TimeLimit wraps the env, which cannot see it: the factory tells it, so rewards
    reading StepState.max_steps get the config's limit, not the registration's 500."""
    from driving.training.factory import make_env

    e = make_env({"id": ENV_ID, "max_episode_steps": 1000, "kwargs": {"map": "loop"}},
                 obs_cfg={"kind": "state"})
    e.reset(seed=0)
    assert e.step(np.array([0.5, 0.5], np.float32))[4]["max_steps"] == 1000
    e.close()


def test_a_fixed_start_is_the_evaluation_start_too(env, caplog):
    # env.kwargs.start_pose once applied to training resets only: evaluations drew random poses.
    from driving.training.metrics import LaneMetrics

    drawn = LaneMetrics().starts(env, 3, seed=5)
    assert len({s.options["pose"] for s in drawn}) == 3 and env.unwrapped.fixed_start() is None
    pose = drawn[0].options["pose"]
    fixed = gym.make(ENV_ID, map="loop", start_pose=pose)
    try:
        starts = LaneMetrics().starts(fixed, 3, seed=5)
        assert [s.options["pose"] for s in starts] == [pose] * 3
        _, info = fixed.reset(seed=1)
        assert (info["x"], info["y"]) == pytest.approx(pose[:2])
    finally:
        fixed.close()
    # a fixed start off the map's road fails when the env is built, not at its first evaluation
    with pytest.raises(ValueError, match="env.kwargs.start_pose: .* off the road"):
        gym.make(ENV_ID, map="loop", start_pose=(-5.0, -5.0, 0.0))
    # A map's start_tile is not used unless asked for, and the env says so.
    with caplog.at_level("INFO", logger="driving.envs.lane_following"):
        gym.make(ENV_ID, map="zigzag", observation="state").close()
    assert "start_tile [1, 6]" in caplog.text


def test_check_env_passes_with_its_render_check():
    """render_modes lists only what can open here: no "human" on a headless machine, so
    gymnasium's check_env renders every listed mode without skipping."""
    e = gym.make(ENV_ID, map="loop")
    check_env(e.unwrapped)
    e.close()


def test_a_forked_async_vector_env_fails_clearly_instead_of_hanging():
    import subprocess
    import sys

    code = ("import gymnasium as gym, driving.envs\n"
            "v = gym.make_vec('duckdrive/LaneFollowing-v0', 2, vectorization_mode='async')\n"
            "v.reset(seed=0)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert "renderer cannot start in a fork" in proc.stderr and "context': 'spawn'" in proc.stderr


@pytest.mark.parametrize("kwargs,field", [
    ({"start_lateral": -1}, "env.start_lateral"),
    ({"start_angle_deg": float("nan")}, "env.start_angle_deg"),
    ({"camera": {"fov_y_deg": 0}}, "env.camera.fov_y_deg"),
    ({"camera": {"fov_y_deg": 400}}, "env.camera.fov_y_deg"),
    ({"obs_width": 100000}, "env.obs_height/obs_width"),
])
def test_impossible_kwargs_fail_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        gym.make(ENV_ID, map="loop", **kwargs)


def test_step_after_close_says_so():
    e = gym.make(ENV_ID, map="loop")
    e.reset(seed=0)
    e.close()
    with pytest.raises(RuntimeError, match="step\\(\\) after close\\(\\)"):
        e.unwrapped.step(np.array([0.5, 0.5], np.float32))


def test_defaults_are_the_recipes_task_and_the_paper_one_kwarg_set_away():
    from driving.envs.lane_following import PAPER_TASK

    e = gym.make(ENV_ID)
    assert e.action_space.low.tolist() == [0.25, 0.25] and e.action_space.high.tolist() == [0.75, 0.75]
    assert "driving" in repr(e.unwrapped.reward) or "lane_speed" in repr(e.unwrapped.reward)
    e.close()
    paper = gym.make(ENV_ID, **PAPER_TASK)
    assert paper.action_space.low.tolist() == [0.0, 0.0] and paper.action_space.high.tolist() == [1.0, 1.0]
    paper.close()
