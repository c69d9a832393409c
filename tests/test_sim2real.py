"""Sim-to-real knobs of the lane env: randomisation, lens, actuation, movers, optional objects, config."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np
import pytest
import yaml

import driving.envs  # noqa: F401
from driving.envs.actuation import ActuationParams, Actuator
from driving.envs.wrappers import UndistortObservation
from driving.sim.lens import Lens, LensParams
from driving.world.map import parse_map

ENV_ID = "duckdrive/LaneFollowing-v0"
CONF = Path(__file__).parents[1] / "conf" / "env" / "lane_following.yaml"
REFERENCE = Path(__file__).parent / "data" / "lane_frames_reference.npz"
OFF = {k: None for k in ("light_azimuth_deg", "light_elevation_deg", "light_intensity",
                         "light_colour", "ground_tint", "ground_colour_jitter", "texture_noise_std",
                         "object_colour", "camera_height", "camera_tilt_deg", "camera_fov_deg",
                         "camera_forward", "camera_lateral", "exposure", "blur_sigma", "noise_std")}
"""Every randomisation range off: a test turns on the ones it is about."""


def _rollout(seed: int, steps: int = 5, **kwargs) -> tuple[np.ndarray, list[dict]]:
    e = gym.make(ENV_ID, **kwargs)
    obs, info = e.reset(seed=seed)
    frames, infos = [obs], [info]
    for _ in range(steps):
        obs, _, _, _, info = e.step(np.array([0.4, 0.45], np.float32))
        frames.append(obs)
        infos.append(info)
    e.close()
    return np.stack(frames), infos


# -- domain randomisation ------------------------------------------------------------------
def test_randomised_env_with_one_seed_gives_one_rollout_and_seeds_differ():
    kw = dict(map="loop_obstacles", randomize={"enabled": True, "distractors": 4})
    a, infos_a = _rollout(3, **kw)
    b, _ = _rollout(3, **kw)
    c, _ = _rollout(4, **kw)
    plain, infos_plain = _rollout(3, map="loop_obstacles")
    assert np.array_equal(a, b)
    assert not np.array_equal(a[0], c[0])
    assert not np.array_equal(a[0], plain[0])
    # The look is drawn after the start pose: a seed starts where it did without randomisation.
    assert (infos_a[0]["x"], infos_a[0]["y"]) == (infos_plain[0]["x"], infos_plain[0]["y"])


@pytest.mark.parametrize("knob", ["light_azimuth_deg", "light_intensity", "ground_tint",
                                  "ground_colour_jitter", "texture_noise_std", "object_colour",
                                  "camera_tilt_deg", "camera_lateral", "exposure", "blur_sigma",
                                  "noise_std"])
def test_each_randomisation_knob_alone_changes_the_frame(knob):
    ranges = {"light_azimuth_deg": [60.0, 60.0], "light_intensity": [0.6, 0.6],
              "ground_tint": [0.8, 0.8], "ground_colour_jitter": [30.0, 30.0],
              "texture_noise_std": [10.0, 10.0], "object_colour": [0.3, 0.3],
              "camera_tilt_deg": [3.0, 3.0], "camera_lateral": [0.02, 0.02],
              "exposure": [1.3, 1.3], "blur_sigma": [1.0, 1.0], "noise_std": [5.0, 5.0]}
    rnd = {**OFF, "enabled": True, knob: ranges[knob]}
    if knob == "light_azimuth_deg":
        rnd["light_elevation_deg"] = [20.0, 20.0]
    pose = {"start_pose": [0.8775 + 0.117, 1.2, math.pi / 2]}  # facing the loop's objects
    e = gym.make(ENV_ID, map="loop_obstacles", randomize=rnd, **pose)
    plain = gym.make(ENV_ID, map="loop_obstacles", **pose)
    changed = np.abs(e.reset(seed=0)[0].astype(int) - plain.reset(seed=0)[0].astype(int)).sum(2) > 0
    e.close()
    plain.close()
    assert changed.mean() > (0.001 if knob == "object_colour" else 0.05)


def test_distractors_stand_off_the_road():
    e = gym.make(ENV_ID, map="loop", randomize={**OFF, "enabled": True, "distractors": 6}).unwrapped
    e.reset(seed=1)
    placed = [d for d in e.scene.appearance.distractors if d is not None]
    assert len(placed) == 6
    for d in placed:
        assert not e.geometry.on_road((d.x, d.y))
        key = e.map.tile_at(d.x, d.y)
        assert key is None or not e.map.tiles[key[1]][key[0]].drivable
    e.close()


def test_a_closed_randomised_scene_comes_back_to_the_next_env_with_its_own_look():
    rnd = {"enabled": True}  # no distractors: the plain env reuses the very same pooled bodies
    baked = {"ground": "baked"}  # the reference's ground (tests/test_sim2real_reference.py)
    e = gym.make(ENV_ID, map="large_loop", randomize=rnd, render=baked)
    e.reset(seed=0)
    e.close()
    plain = gym.make(ENV_ID, map="large_loop", render=baked)
    obs, _ = plain.reset(seed=0)
    plain.close()
    assert np.array_equal(obs, np.load(REFERENCE)["egl_reset"])


# -- lens ------------------------------------------------------------------------------------
def _radtan(lens: Lens, x: float, y: float) -> tuple[float, float]:
    """Brown-Conrady by hand (OpenCV's plumb_bob)."""
    k1, k2, p1, p2, k3 = lens.D
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return lens.K[0, 0] * xd + lens.K[0, 2], lens.K[1, 1] * yd + lens.K[1, 2]


def _equidistant(lens: Lens, x: float, y: float) -> tuple[float, float]:
    r = math.hypot(x, y)
    th = math.atan(r)
    k1, k2, k3, k4 = lens.D
    thd = th * (1 + k1 * th**2 + k2 * th**4 + k3 * th**6 + k4 * th**8)
    return lens.K[0, 0] * x * thd / r + lens.K[0, 2], lens.K[1, 1] * y * thd / r + lens.K[1, 2]


@pytest.mark.parametrize("model", ["radtan", "equidistant"])
def test_distortion_maps_a_known_point_where_the_lens_model_puts_it(model):
    params = LensParams(model=model) if model == "radtan" else LensParams(
        model=model, distortion=(-0.02, 0.003, -0.001, 0.0))
    lens = Lens(params, 160, 120)
    by_hand = _radtan if model == "radtan" else _equidistant
    ray = (0.45, -0.3)
    u, v = by_hand(lens, *ray)
    assert lens.distorted_pixel(np.array(ray)) == pytest.approx((u, v), abs=1e-6)
    # A dot drawn where the wide pinhole render sees the ray shows at (u, v) after the remap.
    wide = np.zeros((lens.render_size[1], lens.render_size[0], 3), np.uint8)
    mx, my = lens.render_pixel(np.array(ray))
    cv2.circle(wide, (int(round(float(mx) * 16)), int(round(float(my) * 16))), 3 * 16,
               (255, 255, 255), -1, cv2.LINE_AA, shift=4)
    img = lens.distort(wide)[..., 0].astype(np.float64)
    rows, cols = np.mgrid[:img.shape[0], :img.shape[1]]
    centroid = ((img * cols).sum() / img.sum(), (img * rows).sum() / img.sum())
    assert centroid == pytest.approx((u, v), abs=0.5)
    # And the map at an output pixel holds the render pixel of that pixel's ray.
    u0, v0 = 30, 100
    r = lens.rays(np.array(float(u0)), np.array(float(v0)))
    assert by_hand(lens, *r) == pytest.approx((u0, v0), abs=1e-3)
    assert (lens.map_x[v0, u0], lens.map_y[v0, u0]) == pytest.approx(lens.render_pixel(r), abs=1e-3)


def test_undistort_wrapper_gives_back_the_pinhole_image_of_the_lens_k():
    e = gym.make(ENV_ID, map="loop", camera={"lens": {"model": "radtan"}})
    lens = e.unwrapped.lens
    # A pinhole frame with the lens's K, drawn from a wide render of a pattern; distort, undistort.
    rw, rh = lens.render_size
    wide = (np.indices((rh, rw)).sum(0) // 6 % 2 * 200).astype(np.uint8)
    wide = np.repeat(cv2.GaussianBlur(wide, (0, 0), 2)[..., None], 3, axis=2)
    u, v = np.meshgrid(np.arange(160.0), np.arange(120.0))
    rays = np.stack([(u - lens.K[0, 2]) / lens.K[0, 0], (v - lens.K[1, 2]) / lens.K[1, 1]], -1)
    pinhole = cv2.remap(wide, *lens.render_pixel(rays), cv2.INTER_LINEAR)
    back = UndistortObservation(e).observation(lens.distort(wide))
    centre = (slice(30, 90), slice(40, 120))
    assert np.abs(back[centre].astype(int) - pinhole[centre].astype(int)).mean() < 6
    obs, _ = e.reset(seed=0)
    assert obs.shape == (120, 160, 3) and UndistortObservation(e).observation(obs).shape == obs.shape
    e.close()


def test_undistort_wrapper_refuses_a_pinhole_env():
    e = gym.make(ENV_ID, map="loop")
    with pytest.raises(ValueError, match="pinhole"):
        UndistortObservation(e)
    e.close()


# -- actuation -------------------------------------------------------------------------------
def test_a_delayed_command_takes_effect_after_the_delay():
    for kwargs in ({"delay_steps": 3}, {"delay_s": 0.1}):  # 0.1 s = 3 steps of 1/30 s
        e = gym.make(ENV_ID, map="straight", actuation=kwargs)
        e.reset(seed=0)
        speeds = [e.step(np.array([0.5, 0.5], np.float32))[4]["v"] for _ in range(5)]
        e.close()
        assert speeds[:3] == [0.0, 0.0, 0.0]
        assert speeds[3:] == pytest.approx([0.5 * 1.2] * 2)


def test_trim_turns_left_gain_scales_and_noise_is_seeded():
    rng = np.random.default_rng(0)
    trimmed = Actuator(ActuationParams(gain=1.2, trim=0.1), 1 / 30)
    trimmed.reset()
    assert trimmed(0.5, 0.5, rng) == pytest.approx((0.55, 0.65))
    kw = dict(map="straight", actuation={"noise_std": 0.05})
    _, a = _rollout(2, **kw)
    _, b = _rollout(2, **kw)
    assert [i["wheels"] for i in a] == [i["wheels"] for i in b]
    # the noise is there (a noiseless rollout's wheels differ) and follows the seed
    _, clean = _rollout(2, map="straight", actuation={})
    _, c = _rollout(3, **kw)
    for noisy, plain_info, other in zip(a[1:], clean[1:], c[1:], strict=True):
        assert np.abs(np.subtract(noisy["wheels"], plain_info["wheels"])).max() > 1e-3
        assert np.abs(np.subtract(noisy["wheels"], other["wheels"])).max() > 1e-3
    assert clean[1]["wheels"] == pytest.approx((0.4, 0.45))


def test_actuation_ranges_draw_each_episode_from_the_seed():
    p = ActuationParams(delay_s_range=(0.0, 0.1), gain_range=(0.9, 1.1), trim_range=(-0.05, 0.05))
    a, b = Actuator(p, 1 / 30), Actuator(p, 1 / 30)
    draws = []
    for rng_a, rng_b in zip(*(map(np.random.default_rng, range(40)) for _ in range(2)), strict=True):
        a.reset(rng_a)
        b.reset(rng_b)
        assert (a.delay, a.params) == (b.delay, b.params)  # the same seed, the same robot
        assert 0 <= a.delay <= 3 and 0.9 <= a.params.gain <= 1.1 and -0.05 <= a.params.trim <= 0.05
        draws.append((a.delay, a.params.gain, a.params.trim))
    assert len({d for d, _, _ in draws}) == 4  # every whole step of delay from 0 to 3 occurs
    assert len({g for _, g, _ in draws}) == 40
    seed = next(k for k in range(40) if draws[k][0] == 3)
    a.reset(np.random.default_rng(seed))  # the drawn robot drives: 3 steps late, its gain and trim
    out = [a(0.5, 0.5, None) for _ in range(4)]
    g, t = a.params.gain, a.params.trim
    assert out[:3] == [(0.0, 0.0)] * 3 and out[3] == pytest.approx((0.5 * (g - t), 0.5 * (g + t)))
    with pytest.raises(ValueError, match="pass the env's RNG"):
        a.reset()


def test_actuation_ranges_are_checked_and_replace_their_fixed_field():
    for bad, match in (({"gain_range": (1.1, 0.9)}, "gain_range: need finite lo <= hi"),
                       ({"trim_range": (0.0,)}, r"trim_range: need \[lo, hi\]"),
                       ({"delay_s_range": (-0.1, 0.1)}, "a delay must be >= 0"),
                       ({"gain": 1.2, "gain_range": (0.9, 1.1)}, "replaces env.actuation.gain")):
        with pytest.raises(ValueError, match=match):
            Actuator(ActuationParams(**bad), 1 / 30)
    # in the env: seeded episodes reproduce, and each reset draws a new robot
    kw = dict(map="straight", actuation={"gain_range": [0.8, 1.2], "delay_s_range": [0.0, 0.1]})
    e = gym.make(ENV_ID, **kw)
    robots = []
    for seed in (0, 1, 0):
        e.reset(seed=seed)
        act = e.unwrapped.actuator
        robots.append((act.delay, act.params.gain))
    e.close()
    assert robots[0] == robots[2] and robots[0] != robots[1]


# -- moving parts and optional objects --------------------------------------------------------
LANE_X = 0.8775 + 0.117  # the straight's northbound right-lane centre


def _straight(objects: dict) -> object:
    tiles = [["grass", "straight/N", "grass"]] * 8
    return parse_map({"tile_size": 0.585, "tiles": tiles, "objects": objects}, name="straight_movers")


def _crossing_duckie(static: bool) -> object:
    # At the road's west kerb, 0.6 m ahead of the robot, facing east (across the road).
    return _straight({"walker": {"kind": "duckie", "pos": [1.03, 8 - 1.8 / 0.585], "rotate": 0,
                                 "height": 0.06, "static": static}})


@pytest.mark.parametrize("moving", [True, False])
def test_a_moving_duckie_blocks_the_lane_and_a_collision_ends_the_episode(moving):
    e = gym.make(ENV_ID, map=_crossing_duckie(static=not moving), start_pose=[LANE_X, 1.2, math.pi / 2],
                 wheel_low=0.0, wheel_high=1.0,  # wheels at 0 wait for the duckie
                 movers={"duckie_pause_s": [5.0, 5.0]})
    env = e.unwrapped
    e.reset(seed=0)
    for _ in range(100):  # stand still while it walks 0.33 m: onto the right lane
        e.step(np.array([0.0, 0.0], np.float32))
    duckie = env.scene.client.getBasePositionAndOrientation(env.scene.object_ids[0])[0]
    if moving:
        assert env.geometry.lane_pose(duckie[:2], math.pi / 2).dist == pytest.approx(0.0, abs=0.06)
    ends = []
    for _ in range(30):
        _, _, terminated, _, info = e.step(np.array([1.0, 1.0], np.float32))
        ends.append(terminated)
        if terminated:
            break
    e.close()
    if moving:
        assert terminated and info["collided"] and info["collided_mover"] and not info["off_road"]
    else:  # a standing duckie at the kerb leaves the lane free
        assert not any(ends)


def test_a_moving_duckiebot_drives_along_its_lane():
    m = _straight({"bot": {"kind": "duckiebot", "pos": [LANE_X / 0.585, 6.0], "rotate": 90,
                           "height": 0.12, "static": False}})
    e = gym.make(ENV_ID, map=m, start_pose=[LANE_X, 0.3, math.pi / 2])
    env = e.unwrapped
    e.reset(seed=0)
    y0 = env.movers.movers[0].y
    for _ in range(60):
        e.step(np.array([0.0, 0.0], np.float32))
    bot = env.movers.movers[0]
    e.close()
    assert bot.y - y0 == pytest.approx(0.2 * 2.0, rel=0.02)
    assert abs(bot.x - LANE_X) < 0.01


def test_optional_objects_are_skipped_unless_asked_for():
    m = _straight({"cone": {"kind": "cone", "pos": [LANE_X / 0.585, 6.0], "height": 0.08,
                            "optional": True}})
    e = gym.make(ENV_ID, map=m)
    asked = gym.make(ENV_ID, map=m, optional_objects=True)
    assert e.unwrapped.map.objects == [] and len(asked.unwrapped.map.objects) == 1
    e.close()
    asked.close()


# -- config ----------------------------------------------------------------------------------
def test_the_configs_knobs_are_off_and_the_held_out_set_builds():
    from driving.training.schema import lane_env_node

    cfg = yaml.safe_load(CONF.read_text())
    kwargs = lane_env_node()["kwargs"]  # what conf/env/lane_following.yaml composes to
    kwargs = {**kwargs, "render": {**kwargs["render"], "ground": "baked"}}  # the reference's
    e = gym.make(ENV_ID, **kwargs)
    obs, _ = e.reset(seed=0)
    e.close()
    assert np.array_equal(obs, np.load(REFERENCE)["egl_reset"])  # the yaml's map is large_loop
    held_out = gym.make(ENV_ID, **{**kwargs, "randomize": cfg["held_out_randomize"]})
    frame, _ = held_out.reset(seed=0)
    held_out.close()
    assert frame.shape == obs.shape and not np.array_equal(frame, obs)


def test_an_env_with_every_knob_on_passes_gymnasiums_checker_and_renders():
    from gymnasium.utils.env_checker import check_env

    e = gym.make(ENV_ID, map=_crossing_duckie(static=False), render_mode="rgb_array",
                 start_pose=[LANE_X, 1.2, math.pi / 2],
                 randomize={"enabled": True, "distractors": 3}, camera={"lens": {"model": "radtan"}},
                 actuation={"delay_steps": 1, "trim": 0.02, "gain": 0.9, "noise_std": 0.01})
    check_env(e.unwrapped, skip_render_check=True)
    e.reset(seed=0)
    e.step(np.array([0.3, 0.3], np.float32))
    frame = e.render()
    e.close()
    assert frame.ndim == 3 and frame.shape[0] == 240


def test_contact_sheet_script_composes_its_hydra_config_and_draws_the_grid():
    import importlib.util

    from hydra import compose, initialize_config_dir

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("contact_sheet", root / "scripts" / "contact_sheet.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    with initialize_config_dir(str(root / "conf"), version_base="1.3"):
        cfg = compose("contact_sheet", overrides=["rows=2", "cols=2", "distractors=0"])
    image = module.sheet(cfg)
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    # the held-out row (darker, stronger colour cast) differs from the training row
    assert not np.array_equal(image[:120], image[120:])
