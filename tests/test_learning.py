"""The learning issue's pieces: the state observation, the best-checkpoint rule, the recipe
presets, typed config errors, and a tiny overlapped training run."""

from __future__ import annotations

import json
import os
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ValidationError

import driving.envs  # noqa: F401
from driving.envs.lane_following import STATE_FIELDS
from driving.experts import LaneFollowingController
from driving.training.factory import load_policy, make_env
from driving.training.workspace import Workspace, exploration_at

os.environ["WANDB_MODE"] = "disabled"
ROOT = Path(__file__).resolve().parents[1]


def config(*overrides: str):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return compose("train", overrides=["logger=none", "train.progress=false", *overrides])


TINY_STATE = ("+recipe=state", "env.kwargs.map=loop", "env.max_episode_steps=40",
              "train.total_steps=240", "train.start_steps=80", "algo.batch_size=16",
              "algo.vector_hidden=[32,32]", "eval.every=120", "eval.episodes=2",
              "eval.final_episodes=2", "checkpoint.every=120", "replay.capacity=2000")


def test_state_observation_reads_the_lane_pose_the_expert_steers_by():
    env = gym.make("duckdrive/LaneFollowing-v0", map="large_loop", observation="state")
    obs, info = env.reset(seed=3)
    assert env.observation_space.shape == (len(STATE_FIELDS),) and obs.dtype == np.float32
    assert obs[0] == pytest.approx(info["lane_dist"] / 0.1, abs=1e-5)
    assert obs[1] == pytest.approx(info["lane_angle"], abs=1e-5) and obs[2] == 1.0
    action = np.array([0.6, 0.4], np.float32)
    obs, *_ = env.step(action)
    np.testing.assert_allclose(obs[-2:], action, atol=1e-6)  # the previous action
    assert obs[6] > 0  # moving forward
    env.close()


def test_state_observation_with_appearance_randomisation_says_it_sees_none(caplog):
    cfg = config("+recipe=state", "env.kwargs.randomize.enabled=true")
    with caplog.at_level("WARNING", logger="driving.training.factory"):
        make_env(cfg.env, cfg.reward, cfg.obs).close()
    assert "changes only the videos" in caplog.text


def test_state_observation_sees_a_curve_ahead_before_the_robot_is_in_it():
    env = gym.make("duckdrive/LaneFollowing-v0", map="large_loop", observation="state",
                   max_episode_steps=400)
    expert = LaneFollowingController(speed=0.5)
    env.reset(seed=0)
    seen_ahead_first = False
    for _ in range(400):
        obs, *_ , info = env.step(expert.act(env))
        if abs(obs[5]) > 0.1 and abs(obs[3]) < 1e-6:  # curvature 0.5 m ahead, none here
            seen_ahead_first = True
            break
    assert seen_ahead_first
    env.close()


def test_obs_vector_on_an_env_without_a_vector_observation_is_an_error():
    with pytest.raises(ValueError, match="obs=vector: duckdrive/LaneFollowing-v0 has no vector"):
        make_env({"id": "duckdrive/LaneFollowing-v0", "kwargs": {"map": "straight"}}, None,
                 {"kind": "vector"})


@pytest.mark.parametrize("recipe", ["state", "encoded", "pixels", "pixels_drq"])
def test_recipe_presets_compose(recipe):
    cfg = config(f"+recipe={recipe}")
    assert cfg.obs.kind == recipe.split("_")[0] and cfg.algo._target_.endswith("TD3Agent")
    assert cfg.replay.save  # a resumed run gets its replay back
    if recipe == "pixels_drq":
        assert cfg.algo.augment_shift == 4 and cfg.replay.n_step == 3 and cfg.algo.shared_encoder
        # the budget the reports trained it for: the plain pixel recipe's 15,000 stops it
        # before it laps (best.pt came at 30,000-35,000)
        assert cfg.train.total_steps == 35_000
    assert cfg.reward.terminal == "add" and cfg.reward.off_road_value == -10
    assert cfg.train.num_threads == 1 and cfg.eval.seed == 1_000_000


@pytest.mark.parametrize("override, key", [
    ("train.total_steps=-5", "train.total_steps"), ("algo.batch_size=0", "algo.batch_size"),
    ("eval.every=0", "eval.every"), ("checkpoint.every=0", "checkpoint.every"),
    ("eval.episodes=0", "eval.episodes"), ("train.updates_per_step=-1", "train.updates_per_step"),
    # each of these once passed and failed later, or silently meant something else
    ("algo.dropout=1.5", "algo.dropout"), ("algo.noise_clip=-1", "algo.noise_clip"),
    ("train.exploration.final=-0.2", "train.exploration.final"), ("seed=-1", "seed"),
    ("eval.max_episode_steps=0", "eval.max_episode_steps"),
    # accepted once and silently without effect
    ("train.exploration.final=0.05", "train.exploration.decay_steps"),
    ("train.curriculum.method=set_curriculum_progress", "train.curriculum.steps"),
    ("train.overlap=true train.asynchronous=false", "train.asynchronous"),
])
def test_impossible_values_fail_before_anything_is_built(override, key, tmp_path):
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        Workspace(config("env=pendulum", *override.split()), run_dir=tmp_path)
    assert not (tmp_path / "train.jsonl").exists()


def test_an_unknown_eval_criterion_fails_before_anything_is_built(tmp_path):
    with pytest.raises(ValueError, match=r"eval\.criterion='lane_metres'.*clean_lane_distance_m"):
        Workspace(config("eval.criterion=lane_metres"), run_dir=tmp_path)
    assert not (tmp_path / "train.jsonl").exists()


def test_best_checkpoint_by_a_chosen_criterion(tmp_path):
    ws = Workspace(config(*TINY_STATE, "eval.criterion=centred_lane_distance_m"), run_dir=tmp_path)
    ws.train()
    evals = [json.loads(line) for line in (tmp_path / "eval.jsonl").read_text().splitlines()]
    assert all(e["criterion"] == "centred_lane_distance_m" for e in evals)
    assert all(e["score"] == e["centred_lane_distance_m"] for e in evals)
    assert ws.timing["env_s"] > 0 and ws.timing["update_s"] > 0  # the loop's split (benchmark)
    # the warm-up's share (80 of 240 steps, no updates to overlap with): part of env_s, and the
    # loop's wall clock to its end at least that
    assert 0 < ws.timing["warmup_env_s"] < ws.timing["env_s"]
    assert ws.timing["warmup_wall_s"] >= ws.timing["warmup_env_s"]
    best = max(evals, key=lambda e: e["score"])
    state = torch.load(tmp_path / "checkpoints" / "best.pt", weights_only=True)
    assert state["step"] == best["step"]


def test_wrong_types_fail_at_composition_naming_the_key():
    with pytest.raises((ConfigCompositionException, ValidationError), match="total_steps"):
        config("train.total_steps=abc")


def test_exploration_schedule_decays_linearly_then_holds():
    assert exploration_at(0, 1.0, 0.1, 100) == 1.0
    assert exploration_at(50, 1.0, 0.1, 100) == pytest.approx(0.55)
    assert exploration_at(500, 1.0, 0.1, 100) == pytest.approx(0.1)
    assert exploration_at(500, 0.3, None, 100) == 0.3


def test_best_checkpoint_keeps_the_best_driving_evaluation(tmp_path):
    ws = Workspace(config(*TINY_STATE), run_dir=tmp_path)
    ws.train()
    evals = [json.loads(line) for line in (tmp_path / "eval.jsonl").read_text().splitlines()]
    assert all(e["criterion"] == "clean_net_lane_distance_m" for e in evals)
    best = max(evals, key=lambda e: e["score"])
    state = torch.load(tmp_path / "checkpoints" / "best.pt", weights_only=True)
    assert state["step"] == best["step"] and state["best_score"] == best["score"]
    results = json.loads((tmp_path / "results.json").read_text())
    assert len(results["episodes"]) == 2 and "laps" in results["summary"]
    # The run folder alone rebuilds the agent and its env (best.pt first).
    policy = load_policy(tmp_path)
    assert policy.checkpoint.name == "best.pt"
    env = policy.make_env()
    obs, _ = env.reset(seed=0)
    assert env.action_space.contains(policy.act(obs))
    env.close()


def test_a_worse_evaluation_never_replaces_best_pt(tmp_path, monkeypatch):
    # Scripted scores (5, 3, 4 at steps 80, 160, 240): best.pt must stay the first evaluation's,
    # whatever the tiny run would have scored.
    import driving.training.workspace as workspace_mod

    scores = iter([5.0, 3.0, 4.0, 0.0])

    def scripted(env, policy, n, seed, on_episode=None, starts=None, progress=None):
        score = next(scores)
        return {"clean_net_lane_distance_m": score, "episode_return": score, "episodes": n}, []

    monkeypatch.setattr(workspace_mod, "evaluate", scripted)
    ws = Workspace(config(*TINY_STATE, "eval.every=80", "checkpoint.every=80"), run_dir=tmp_path)
    ws.train()
    evals = [json.loads(line) for line in (tmp_path / "eval.jsonl").read_text().splitlines()]
    assert [(e["step"], e["score"], e["best_score"]) for e in evals] == [
        (80, 5.0, 5.0), (160, 3.0, 5.0), (240, 4.0, 5.0)]
    state = torch.load(tmp_path / "checkpoints" / "best.pt", weights_only=True)
    assert state["step"] == 80 and state["best_score"] == 5.0
    latest = torch.load(tmp_path / "checkpoints" / "latest.pt", weights_only=True)
    assert latest["step"] == 240


def test_the_default_criterion_cannot_be_gamed_by_circles_and_old_runs_keep_theirs(tmp_path):
    # A DrQ seed's circles (25.5 lane metres, 3.8 net) became its best.pt under the old
    # default, clean lane metres; the default is now the net metres, and the run saves it.
    from driving import checkpoint

    ws = Workspace(config(*TINY_STATE, "train.total_steps=120", "eval.final_episodes=0"),
                   run_dir=tmp_path)
    ws.train()
    state = checkpoint.load(tmp_path / "checkpoints" / "latest.pt")
    assert state["config"]["eval"]["criterion"] == "clean_net_lane_distance_m"
    # A checkpoint saved with criterion null kept best.pt by the old default: resuming it
    # under the new one would compare net metres with a clean-metres best score.
    state["config"]["eval"]["criterion"] = None
    torch.save(state, tmp_path / "checkpoints" / "latest.pt")
    with pytest.raises(checkpoint.CheckpointError,
                       match=r"eval\.criterion: 'clean_lane_distance_m' -> 'clean_net_lane_distance_m'"
                             r"[\s\S]*pass that to continue it"):
        Workspace(config(*TINY_STATE, "train.total_steps=240", "train.resume=true"),
                  run_dir=tmp_path)
    resumed = Workspace(config(*TINY_STATE, "train.total_steps=240", "train.resume=true",
                               "eval.criterion=clean_lane_distance_m"), run_dir=tmp_path)
    assert resumed.step == 120 and resumed.criterion == "clean_lane_distance_m"
    resumed.close()


def test_tiny_overlapped_training_run_in_spawned_workers(tmp_path):
    ws = Workspace(config(*TINY_STATE, "train.num_envs=2", "train.overlap=true",
                          "eval.final_episodes=0"), run_dir=tmp_path)
    assert ws.envs.vector is not None
    ws.train()
    rows = [json.loads(line) for line in (tmp_path / "train.jsonl").read_text().splitlines()]
    assert rows and all(r["episode_length"] <= 40 for r in rows)
    assert [r["step"] for r in rows] == sorted(r["step"] for r in rows)
    state = torch.load(tmp_path / "checkpoints" / "latest.pt", weights_only=True)
    assert state["step"] == 240 and state["agent"]["num_updates"] > 100


@pytest.mark.parametrize("kwargs, match", [
    ({"dt": 0.0}, "env.dt"), ({"obs_height": 0}, "obs_height"), ({"start_tile": [0, 0]}, "start_tile"),
    ({"render_mode": "human"}, "headless"),
])
def test_bad_lane_env_arguments_fail_at_construction(kwargs, match, monkeypatch):
    from driving.envs.lane_following import LaneFollowingEnv

    monkeypatch.delenv("DISPLAY", raising=False)  # human rendering needs one
    with pytest.raises(ValueError, match=match):
        # the class itself: gym.make wraps an env without "human" in HumanRendering instead
        LaneFollowingEnv(map="loop", **kwargs)


def test_lane_env_refuses_bad_poses_and_calls_out_of_order():
    env = gym.make("duckdrive/LaneFollowing-v0", map="loop").unwrapped
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.array([0.5, 0.5], np.float32))
    env.reset(seed=0)
    before = (env.state.x, env.state.y)
    with pytest.raises(ValueError, match="finite"):
        env.reset(options={"pose": [float("nan"), 0.0, 0.0]})
    assert (env.state.x, env.state.y) == before
    env.close()
    with pytest.raises(RuntimeError, match="after close"):
        env.reset()


def test_symmetric_actions_map_onto_the_wheel_range():
    env = gym.make("duckdrive/LaneFollowing-v0", map="loop", symmetric_actions=True,
                   wheel_low=0.25, wheel_high=0.75, observation="state")
    assert list(env.action_space.low) == [-1, -1] and list(env.action_space.high) == [1, 1]
    env.reset(seed=0)
    *_, info = env.step(np.array([-1.0, 1.0], np.float32))
    assert info["wheels"] == pytest.approx((0.25, 0.75))
    assert env.metadata["render_fps"] == 30
    assert "goal_distance" not in info and "ranges" not in info
    env.close()


@pytest.mark.parametrize("kwargs, match", [({"goal_radius": -1}, "goal_radius"),
                                           ({"goal": [50.0, 0.5]}, "outside")])
def test_bad_navigation_arguments_fail_at_construction(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("duckdrive/GoalNavigation-v0", **kwargs)


def test_cuda_batches_go_through_pinned_memory_without_blocking(monkeypatch):
    from driving.agents import device as dev

    calls = []
    monkeypatch.setattr(torch.Tensor, "pin_memory", lambda self: calls.append("pin") or self)
    real_to = torch.Tensor.to

    def fake_to(self, *args, **kwargs):
        if args and isinstance(args[0], torch.device):
            calls.append(("to", args[0].type, kwargs.get("non_blocking")))
            return self
        return real_to(self, *args, **kwargs)

    monkeypatch.setattr(torch.Tensor, "to", fake_to)
    dev.to_device(np.zeros((4, 3), np.uint8), torch.device("cuda"))
    assert calls == ["pin", ("to", "cuda", True)]


def test_cpu_batches_view_the_numpy_array_and_metrics_are_floats():
    from driving.agents import device as dev

    array = np.arange(6, dtype=np.float32)
    assert np.shares_memory(dev.to_device(array, torch.device("cpu")).numpy(), array)
    metrics = {"critic_loss": torch.tensor(1.5), "q": torch.tensor(-2.0)}
    assert dev.metrics_out(metrics, torch.device("cpu")) == {"critic_loss": 1.5, "q": -2.0}
    on_gpu = dev.metrics_out(metrics, torch.device("cuda"))
    assert all(isinstance(v, torch.Tensor) for v in on_gpu.values())  # no host read


def test_loop_averages_device_tensor_metrics_only_when_logging():
    from driving.training.workspace import _Averages

    averages = _Averages()
    for value in (1.0, 3.0):
        averages.add({"critic_loss": torch.tensor(value)})
    averages.add({"critic_loss": torch.tensor(5.0), "actor_loss": torch.tensor(2.0)})
    means = averages.means()
    assert means["critic_loss"] == pytest.approx(3.0) and means["actor_loss"] == pytest.approx(2.0)


def test_ddpg_presets_stay_ddpg_and_td3_presets_get_td3s_fixes():
    for name in ("algo=ddpg", "algo=ddpg_modified", "+experiment=paper_ddpg_baseline"):
        cfg = config(name)
        assert cfg.algo._target_.endswith("DDPGAgent")
        assert cfg.algo.policy_noise == 0.0 and cfg.algo.policy_delay == 1, name
    for name in ("algo=td3", "algo=td3_modified", "+recipe=state"):
        cfg = config(name)
        assert (cfg.algo.policy_noise, cfg.algo.noise_clip, cfg.algo.policy_delay) == (0.2, 0.5, 2), name


def test_reward_chosen_by_name_through_gym_make():
    env = gym.make("duckdrive/LaneFollowing-v0", map="loop", observation="state",
                   reward="tile_penalty", reward_kwargs={"R": 7.0, "delta": 1.0})
    env.reset(seed=0)
    *_, info = env.step(np.array([0.5, 0.5], np.float32))
    assert "tile" in info["reward_terms"]
    env.close()
    with pytest.raises(ValueError, match="not one of"):
        gym.make("duckdrive/LaneFollowing-v0", map="loop", reward="no_such_reward")


def test_sb3_td3_trains_on_the_tile_penalty_reward_chosen_by_name():
    sb3 = pytest.importorskip("stable_baselines3")
    env = gym.make("duckdrive/LaneFollowing-v0", map="loop", observation="state",
                   symmetric_actions=True, reward="tile_penalty", max_episode_steps=50)
    model = sb3.TD3("MlpPolicy", env, learning_starts=50, batch_size=16,
                    policy_kwargs={"net_arch": [32, 32]}, seed=0, device="cpu")
    model.learn(total_timesteps=200)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action)
    env.close()


def test_wandb_offline_run_carries_the_evaluation_video(tmp_path, monkeypatch):
    pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_MODE", "offline")  # never a network call
    monkeypatch.setenv("WANDB_SILENT", "true")
    cfg = config("env=pendulum", "logger=offline", "train.total_steps=60", "train.start_steps=30",
                 "algo.batch_size=8", "algo.vector_hidden=[8,8]", "eval.every=60", "eval.episodes=1",
                 "eval.video=true", "checkpoint.every=60")
    cfg.eval.video = True
    ws = Workspace(cfg, run_dir=tmp_path)
    ws.video.record = lambda env: None  # Pendulum needs pygame to draw: feed a frame instead
    frames = {"n": 0}

    def init(env, name, enabled=True):
        import imageio.v2 as imageio

        path = tmp_path / "videos" / f"{name}.mp4"
        path.parent.mkdir(exist_ok=True)
        imageio.mimsave(path, [np.zeros((32, 32, 3), np.uint8)] * 4, fps=4, macro_block_size=1)
        frames["n"] += 1
        ws.video._path = path

    ws.video.init = init
    ws.video.save = lambda: ws.video._path
    ws.train()
    media = list((tmp_path / "wandb").rglob("*.mp4"))
    assert frames["n"] >= 1 and media, "the offline wandb run holds the evaluation video"


def test_each_job_in_one_process_runs_wandb_in_its_own_mode(tmp_path, monkeypatch):
    # wandb keeps the settings of its first run in a process: a multirun's later job (or a
    # later test) ran in the first one's mode (disabled where it asked for offline) until the
    # Logger passed the mode on as well as setting WANDB_MODE.
    pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_SILENT", "true")
    tiny = ("env=pendulum", "logger=offline", "train.total_steps=40", "train.start_steps=20",
            "algo.batch_size=8", "algo.vector_hidden=[8,8]", "eval.every=1000", "eval.episodes=1",
            "eval.final_episodes=0", "eval.video=false", "checkpoint.every=1000")
    for k, mode in enumerate(("disabled", "offline", "disabled")):
        monkeypatch.setenv("WANDB_MODE", mode)
        run_dir = tmp_path / f"{k}_{mode}"
        Workspace(config(*tiny), run_dir=run_dir).train()
        written = list((run_dir / "wandb").glob("offline-run-*"))
        assert bool(written) == (mode == "offline"), (mode, written)


def test_tensorboard_logger_writes_the_same_scalars(tmp_path):
    pytest.importorskip("tensorboard")
    cfg = config("env=pendulum", "logger=tensorboard", "train.total_steps=60", "train.start_steps=30",
                 "algo.batch_size=8", "algo.vector_hidden=[8,8]", "eval.every=60", "eval.episodes=1",
                 "eval.video=false", "checkpoint.every=60")
    Workspace(cfg, run_dir=tmp_path).train()
    assert list((tmp_path / "tensorboard").glob("events.out.tfevents.*"))


def test_expert_warmup_fills_the_replay_with_driving_and_random_does_not(tmp_path):
    """train.warmup.policy=expert: the PD expert (plus noise) drives the first start_steps."""
    steps = ("train.total_steps=80", "train.start_steps=80", "eval.every=1000",
             "checkpoint.every=1000", "eval.final_episodes=0")
    kept = {}
    for policy in ("random", "expert"):
        run = Workspace(config(*TINY_STATE, *steps, f"train.warmup.policy={policy}",
                               "train.warmup.noise=0.1", f"hydra.run.dir={tmp_path / policy}"),
                        tmp_path / policy)
        run.train()
        buffer = run.replay.buffers[0]
        kept[policy] = (buffer.terminated[:buffer._filled].sum(), buffer.reward[:buffer._filled].mean())
        run.close()
    # The expert stays on the road for 80 steps (40-step episodes truncate); random actions leave it.
    assert kept["expert"][0] == 0 and kept["random"][0] > 0
    assert kept["expert"][1] > kept["random"][1]


def test_expert_warmup_needs_the_in_process_env():
    from driving.training.schema import validate

    with pytest.raises(ValueError, match="train.warmup.policy=expert .* train.num_envs=1"):
        validate(config(*TINY_STATE, "train.warmup.policy=expert", "train.num_envs=2"))
    with pytest.raises(ValueError, match="train.warmup.policy must be random or expert"):
        validate(config(*TINY_STATE, "train.warmup.policy=pd"))


def test_n_step_training_runs_and_records_the_setting(tmp_path):
    run = Workspace(config(*TINY_STATE, "replay.n_step=3", f"hydra.run.dir={tmp_path}"), tmp_path)
    run.train()
    assert run.replay.buffers[0].n_step == 3 and run.config["replay"]["n_step"] == 3
    assert run.replay.sample(8).discount is not None
    run.close()


def test_train_benchmark_splits_the_warm_up_from_the_steady_loop():
    from driving.analysis.bench_train import measure

    row = measure("state", 160, overlap=False, num_envs=1, autoencoder=None)
    assert row["warmup_steps"] == 40 and row["updates"] > 0
    assert len(row["loadavg_before"].split()) == 5 and len(row["loadavg"].split()) == 5
    assert 0 < row["warmup_env_s"] < row["env_s"] and 0 < row["warmup_wall_s"] < row["wall_s"]
    assert row["steady_env_steps_per_s"] > 0
    # overlap can at best hide the shorter of (env after the warm-up, updates): never below 1
    assert row["overlap_bound"] >= 1 and row["steady_overlap_bound"] >= 1


def test_a_run_with_a_fixed_start_is_evaluated_on_another_map_from_drawn_starts(tmp_path):
    from omegaconf import OmegaConf

    from driving.training.factory import run_env

    cfg = OmegaConf.to_container(config("+recipe=state", "env.kwargs.map=loop"), resolve=True)
    probe = run_env(cfg, tmp_path)
    pose = probe.unwrapped.sample_pose(np.random.default_rng(0))
    probe.close()
    cfg["env"]["kwargs"]["start_pose"] = list(pose)
    own = run_env(cfg, tmp_path)
    assert own.unwrapped.fixed_start() == tuple(pose)
    own.close()
    other = run_env(cfg, tmp_path, map="large_loop")  # the loop's pose means nothing there
    assert other.unwrapped.fixed_start() is None
    other.close()
