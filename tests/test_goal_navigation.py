"""GoalNavigationEnv: sensor geometry, termination, observation layout, layouts, vector envs, training."""

import math
import os
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hydra import compose, initialize_config_dir

import driving.envs  # noqa: F401  (registers the ids)
from driving.envs.goal_navigation import GoalNavigationEnv
from driving.experts import ExpertPolicy, GreedyGoalSeeker
from driving.sim.sensors import PRESETS, RangeSensor, RayWorld, Solid, make_sensor_spec
from driving.training.rollout import evaluate
from rewards.epuck import epuck_reward

os.environ["WANDB_MODE"] = "disabled"
ROOT = Path(__file__).resolve().parents[1]
EMPTY = {"boxes": 0, "cylinders": 0}


def empty_env(**kwargs) -> GoalNavigationEnv:
    kwargs.setdefault("obstacles", EMPTY)
    return GoalNavigationEnv(**kwargs)


# -- sensors ---------------------------------------------------------------------------------

def test_laser20_sectors_cover_the_front_half_from_the_right():
    spec = PRESETS["laser20"]
    assert spec.num_sectors == 20
    assert spec.angles_deg[0] == pytest.approx(-85.5) and spec.angles_deg[-1] == pytest.approx(85.5)
    sensor = RangeSensor(make_sensor_spec("laser20", rays_per_sector=9))
    assert np.degrees(sensor.ray_angles[0, 0]) == pytest.approx(-89.5)
    assert np.degrees(sensor.ray_angles[-1, -1]) == pytest.approx(89.5)
    assert np.degrees(np.diff(sensor.ray_angles[3])) == pytest.approx([1.0] * 8)


def test_a_box_ahead_reads_its_distance_in_the_centre_sectors_only():
    world = RayWorld()
    try:
        # A 1 m wide face 1.4 m ahead: it spans atan(0.5 / 1.4) = 19.7 degrees each side.
        world.set_solids([Solid("box", 1.5, 0.0, 0.0, 0.2, 1.0, 0.3)])
        sensor = RangeSensor(make_sensor_spec("laser20", max_range=3.0))
        ranges = sensor.cast(world.client, 0.0, 0.0, 0.0, world.offset)
        assert ranges[9] == pytest.approx(1.4, abs=2e-3) and ranges[10] == pytest.approx(1.4, abs=2e-3)
        assert np.all(ranges[7:13] < 1.5)
        assert np.all(ranges[:6] == 3.0) and np.all(ranges[14:] == 3.0)
        # Turned 90 degrees left, the box is on the right: sector 0.
        ranges = sensor.cast(world.client, 0.0, 0.0, math.pi / 2, world.offset)
        assert ranges[0] == pytest.approx(1.4, abs=2e-3) and np.all(ranges[3:] == 3.0)
        # The e-puck's ps2 looks right (-90 degrees), from its mount 0.08 m out.
        epuck = RangeSensor(make_sensor_spec("epuck8", max_range=2.0))
        ranges = epuck.cast(world.client, 0.0, 0.0, math.pi / 2, world.offset)
        assert ranges[2] == pytest.approx(1.4 - 0.08, abs=1e-3)
        assert ranges[5] == pytest.approx(2.0)
    finally:
        world.close()


def test_noise_and_parked_bodies():
    world = RayWorld()
    try:
        world.set_solids([Solid("cylinder", 1.0, 0.0, 0.0, 0.4, 0.4, 0.3)])
        sensor = RangeSensor(make_sensor_spec("laser20", noise_std=0.05))
        true = sensor.cast(world.client, 0.0, 0.0, 0.0, world.offset)
        noisy = sensor.add_noise(true, np.random.default_rng(0))
        assert true[9] == pytest.approx(0.8, abs=0.01)
        assert np.all((noisy >= 0) & (noisy <= sensor.max_range)) and not np.allclose(noisy, true)
        world.set_solids([])  # parked below the ray plane: nothing is seen
        assert np.all(sensor.cast(world.client, 0.0, 0.0, 0.0, world.offset) == sensor.max_range)
    finally:
        world.close()


def test_wall_at_a_known_distance_reads_it_in_the_right_sector():
    env = empty_env()
    w, h = env.extent
    env.reset(seed=0, options={"start_pose": (w - 1.0, h / 2, math.pi / 2), "goal": (1.0, 1.0)})
    ranges = env.ranges
    assert ranges[0] == pytest.approx(1.0, abs=2e-3)  # the east wall, on the right
    assert ranges[9] == pytest.approx(h / 2, abs=5e-3)  # the north wall, ahead
    env.close()


# -- termination -------------------------------------------------------------------------------

def test_reaching_the_goal_terminates_with_the_goal_reward():
    env = gym.make("duckdrive/GoalNavigation-v0", obstacles=EMPTY)
    env.reset(seed=0, options={"start_pose": (1.0, 2.0, 0.0), "goal": (1.6, 2.0)})
    for _ in range(20):
        _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
        if terminated:
            break
    assert terminated and not truncated and info["reached_goal"] and not info["collided"]
    assert reward == 100.0 and info["reward_terms"]["goal"] == 100.0
    assert info["goal_distance"] < 0.3
    env.close()


def test_driving_into_a_wall_terminates_as_a_collision():
    env = gym.make("duckdrive/GoalNavigation-v0", obstacles=EMPTY)
    env.reset(seed=0, options={"start_pose": (0.5, 2.0, math.pi), "goal": (3.0, 2.0)})
    for _ in range(20):
        _, reward, terminated, _, info = env.step(np.array([1.0, 0.0]))
        if terminated:
            break
    assert terminated and info["collided"] and not info["reached_goal"] and reward == -100.0
    assert info["min_range"] < 0.15
    env.close()


def test_footprint_collision_without_the_range_threshold():
    env = empty_env(collision_distance=None)
    env.reset(seed=0, options={"start_pose": (0.5, 2.0, math.pi), "goal": (3.0, 2.0)})
    x_at_hit = None
    for _ in range(30):
        _, _, terminated, _, info = env.step(np.array([1.0, 0.0]))
        if terminated:
            x_at_hit = info["x"]
            break
    # The footprint's front is 0.11 m ahead of the axle: contact near x = 0.11.
    assert info["collided"] and x_at_hit == pytest.approx(0.11, abs=0.06)
    assert env.footprint_collides(1.0, 1.0, 0.0) is False
    env.close()


def test_time_limit_truncates():
    env = gym.make("duckdrive/GoalNavigation-v0", obstacles=EMPTY, max_episode_steps=5)
    env.reset(seed=0, options={"start_pose": (2.0, 2.0, 0.0), "goal": (1.0, 1.0)})
    for _ in range(5):
        _, _, terminated, truncated, _ = env.step(np.array([-1.0, 0.0]))  # standing still
    assert truncated and not terminated
    env.close()


# -- observations and actions ------------------------------------------------------------------

def test_observation_layout_laser20():
    env = empty_env()
    obs, _ = env.reset(seed=0, options={"start_pose": (1.0, 1.0, 0.0), "goal": (1.0, 2.0)})
    assert env.observation_space.shape == (24,) and obs.dtype == np.float32
    assert env.observation_space.contains(obs)
    assert np.allclose(obs[:20], env.ranges / 3.0)
    assert obs[20] == pytest.approx(1.0 / env.diagonal)  # goal 1 m away
    assert obs[21] == pytest.approx(0.5)  # 90 degrees to the left (counter-clockwise +), / pi
    assert obs[22] == 0.0 and obs[23] == 0.0
    obs, *_ = env.step(np.array([1.0, 0.5]))
    assert obs[22] == pytest.approx(1.0) and obs[23] == pytest.approx(0.5)
    env.close()
    raw = empty_env(normalize_obs=False)
    obs, _ = raw.reset(seed=0, options={"start_pose": (1.0, 1.0, 0.0), "goal": (1.0, 2.0)})
    assert obs[20] == pytest.approx(1.0) and obs[21] == pytest.approx(math.pi / 2)
    obs, *_ = raw.step(np.array([0.0, -1.0]))
    assert obs[22] == pytest.approx(0.25) and obs[23] == pytest.approx(-1.0)
    raw.close()


def test_epuck_layout_and_gas_turning():
    env = empty_env(sensor={"preset": "epuck8"}, include_velocity=False, action_mode="gas_turning",
                    reward=epuck_reward(), goal_radius=0.1)
    obs, _ = env.reset(seed=0, options={"start_pose": (1.0, 1.0, 0.0), "goal": (2.0, 1.0)})
    assert obs.shape == (10,) and env.observation_space.contains(obs)
    # left = gas + turning, right = gas - turning: positive turning turns clockwise.
    _, _, _, _, info = env.step(np.array([0.0, 0.5]))
    assert info["omega"] < 0 and info["v"] == pytest.approx(0.0)
    _, _, _, _, info = env.step(np.array([0.5, 0.0]))
    assert info["v"] > 0 and info["omega"] == pytest.approx(0.0)
    assert set(info["reward_terms"]) >= {"target", "time", "receding"}
    env.close()


def test_camera_dict_observation():
    env = empty_env(camera=True, render={"backend": "tiny"}, obs_height=30, obs_width=40,
                    render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"state", "image"} and obs["image"].shape == (30, 40, 3)
    assert env.observation_space.contains(obs)
    assert env.render().ndim == 3
    env.close()


# -- layouts, goals, curriculum, rendering -----------------------------------------------------

def test_same_seed_same_scenario_and_obstacles_move_between_episodes():
    a, b = GoalNavigationEnv(), GoalNavigationEnv()
    oa, ia = a.reset(seed=7)
    ob, ib = b.reset(seed=7)
    # Scenes at different offsets of the shared client can differ in the last bits of a hit.
    assert np.allclose(oa, ob, atol=1e-4) and a.obstacles == b.obstacles and a.goal == b.goal
    first = a.obstacles
    a.reset()
    assert a.obstacles != first and len(a.obstacles) == 6
    for env in (a, b):
        lo, hi = env.goal_distance
        assert lo - 1e-9 <= ia["start_goal_distance"] <= hi + 1e-9
        s = env.state
        assert not env.footprint_collides(s.x, s.y, s.heading)
        env.close()
    fixed = GoalNavigationEnv(obstacles={"randomize": False, "layout_seed": 3})
    fixed.reset(seed=0)
    layout = fixed.obstacles
    fixed.reset(seed=1)
    assert fixed.obstacles == layout
    fixed.close()


def test_goal_distance_curriculum_grows():
    env = empty_env(goal_distance=(0.5, 3.0), curriculum_steps=100, curriculum_start=1.0)
    assert env.goal_distance_range() == (0.5, 1.0)
    env.reset(seed=0)
    for _ in range(50):
        env.step(np.array([-1.0, 0.0]))
    assert env.goal_distance_range() == pytest.approx((0.5, 2.0))
    env.set_curriculum_progress(1.0)
    assert env.goal_distance_range() == (0.5, 3.0)
    for seed in range(5):
        _, info = env.reset(seed=seed, options={"goal_distance": (0.6, 0.7)})
        assert 0.6 - 1e-9 <= info["start_goal_distance"] <= 0.7 + 1e-9
    env.close()


def test_render_and_bodies_are_reused():
    env = GoalNavigationEnv(render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape[2] == 3 and frame.shape[0] % 2 == 0
    client = env.world.client
    env.close()
    count = client.getNumBodies()
    for _ in range(3):
        env = GoalNavigationEnv()
        env.reset(seed=1)
        env.close()
    assert client.getNumBodies() == count


def test_seeded_evaluation_is_reproducible():
    env = gym.make("duckdrive/GoalNavigation-v0")
    policy = ExpertPolicy(env, GreedyGoalSeeker())
    first, _ = evaluate(env, policy, 3, 1_000_000)
    again, _ = evaluate(env, policy, 3, 1_000_000)
    assert first == again and first["episodes"] == 3
    assert first["reached_goal"] + first["collided"] + first["timed_out"] == pytest.approx(1.0)
    env.close()


# -- configs, vector envs, training ------------------------------------------------------------

def _compose(overrides):
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose(config_name="train", overrides=overrides)


def test_presets_build_envs():
    from driving.training.factory import make_env

    for experiment, shape in (("nav_td3", (24,)), ("nav_epuck_ddpg", (10,))):
        cfg = _compose([f"+experiment={experiment}"])
        assert cfg.obs.kind == "vector"
        env = make_env(cfg.env, cfg.reward, cfg.obs)
        obs, _ = env.reset(seed=0)
        assert obs.shape == shape
        env.step(env.action_space.sample())
        env.close()


def test_async_vector_env_spawns_workers():
    from driving.training.factory import make_vector_env

    cfg = _compose(["+experiment=nav_td3"])
    envs = make_vector_env(cfg.env, cfg.reward, cfg.obs, 2, asynchronous=True)
    try:
        obs, _ = envs.reset(seed=0)
        assert obs.shape == (2, 24)
        obs, reward, *_ = envs.step(np.zeros((2, 2), np.float32))
        assert obs.shape == (2, 24) and reward.shape == (2,)
        assert envs.call("goal_distance_range") == ((0.5, 3.5), (0.5, 3.5))
    finally:
        envs.close()


def test_tiny_training_run_through_the_one_workspace(tmp_path):
    from driving import checkpoint
    from driving.training.workspace import Workspace

    cfg = _compose(["+experiment=nav_td3", "train.total_steps=400", "train.start_steps=100",
                    "algo.batch_size=16", "train.num_envs=2", "train.asynchronous=false",
                    "eval.every=200", "eval.episodes=1", "eval.final_episodes=2", "eval.video=true",
                    "train.curriculum.steps=200", "algo.vector_hidden=[32,32]",
                    "env.max_episode_steps=50", "replay.capacity=1000", "train.num_threads=1"])
    Workspace(cfg, run_dir=tmp_path).train()
    results = __import__("json").loads((tmp_path / "results.json").read_text())
    assert results["summary"]["episodes"] == 2 and len(results["episodes"]) == 2
    assert {"reached_goal", "collided", "timed_out", "success"} <= set(results["summary"])
    assert (tmp_path / "checkpoints" / "latest.pt").exists()
    assert (tmp_path / "checkpoints" / "best.pt").exists()
    assert (tmp_path / "eval.jsonl").read_text().count("\n") == 2
    assert list((tmp_path / "videos").glob("*.mp4"))
    state = checkpoint.load(tmp_path / "checkpoints" / "latest.pt")
    assert state["agent"]["actor"]["head.0.weight"].shape == (32, 24)
    assert state["step"] == 400


def test_each_env_brings_its_reward_and_refuses_the_other_worlds():
    # The lane reward was once the default on the goal arena (no lane: only its terminal paid)
    # and was recorded for Pendulum, which computes its own.
    from driving.training.factory import make_env
    from rewards.registry import make_reward

    assert _compose(["env=goal_navigation"]).reward._target_ == "rewards.goal.goal_reward"
    assert _compose(["env=goal_navigation_epuck"]).reward._target_ == "rewards.epuck.epuck_reward"
    assert _compose(["env=pendulum"]).reward is None
    cfg = _compose(["env=goal_navigation", "reward=lane"])
    with pytest.raises(ValueError, match="'rewards.lane.lane_reward' is a lane-world reward"):
        make_env(cfg.env, cfg.reward, cfg.obs)
    with pytest.raises(ValueError, match="goal-world reward"):
        make_reward("epuck", world="lane")
    make_reward("tile_penalty", world="lane")
    cfg = _compose(["env=pendulum", "reward=lane"])
    with pytest.raises(ValueError, match="Pendulum-v1 computes its own reward"):
        make_env(cfg.env, cfg.reward, cfg.obs)
    # the e-puck table's own goal radius and step limit against the env's
    with pytest.raises(ValueError, match=r"reward.target_radius=0.1 is inside .*goal_radius=0.3"):
        empty_env(reward=epuck_reward())
    empty_env(reward=epuck_reward(target_radius=0.3, step_limit=500)).close()
    with pytest.raises(ValueError, match="gas_turning commands the wheels"):
        empty_env(action_mode="gas_turning", max_linear_speed=0.3)
    cfg = _compose(["env=goal_navigation", "obs=pixels"])
    with pytest.raises(ValueError, match="obs=pixels: .* has a vector observation"):
        make_env(cfg.env, cfg.reward, cfg.obs)


def test_a_run_saved_with_the_old_default_reward_still_evaluates(tmp_path, caplog):
    # Runs written before each env config brought its reward saved the lane reward for
    # Pendulum and the goal arena; rebuilding their env must not refuse them.
    from omegaconf import OmegaConf

    from driving.training.factory import run_env

    lane = OmegaConf.to_container(_compose([]).reward)
    for env_name in ("goal_navigation", "pendulum"):
        cfg = OmegaConf.to_container(_compose([f"env={env_name}"]), resolve=True)
        cfg["reward"] = lane
        with caplog.at_level("WARNING", logger="driving.training.factory"):
            env = run_env(cfg, tmp_path)
        env.reset(seed=0)
        env.close()
    assert "evaluated with the env's goal reward" in caplog.text
    assert "computes its own; ignored" in caplog.text



def test_a_resume_continues_the_envs_own_curriculum(tmp_path):
    # env.kwargs.curriculum_steps counts the env's own steps; a resumed run's fresh env began
    # that count at 0 again, so its goals shrank back to curriculum_start.
    from driving.training.workspace import Workspace

    run = ["env=goal_navigation", "algo=td3", "obs=vector", "train.total_steps=120",
           "train.start_steps=50", "algo.batch_size=16", "algo.vector_hidden=[16,16]",
           "eval.every=1000", "eval.episodes=1", "eval.final_episodes=1", "eval.video=false",
           "env.max_episode_steps=30", "replay.capacity=500", "train.num_threads=1",
           "env.kwargs.curriculum_steps=1000", "env.kwargs.curriculum_start=1.0"]
    Workspace(_compose(run), run_dir=tmp_path).train()
    resumed = Workspace(_compose([*run, "train.total_steps=200", "train.resume=true"]),
                        run_dir=tmp_path)
    try:
        env = resumed.envs.env.unwrapped
        assert resumed.step == 120 and env.total_steps == 120
        lo, hi = env.goal_distance_range()
        assert hi > env.curriculum_start
        resumed.train()
        assert env.total_steps == 200
    finally:
        resumed.close()
