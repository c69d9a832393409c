"""The autoencoder path: model shapes, frame shards, pretraining, EncodeObservation, training."""

import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

from autoencoder.data import FrameDataset, complete_shards, read_shard, split_of
from autoencoder.model import (
    CheckpointMismatch,
    ConvAutoencoder,
    checkpoint_payload,
    load_autoencoder,
    to_input,
)
from autoencoder.pretrain import pretrain
from driving import checkpoint
from driving.checkpoint import CheckpointError
from driving.training.factory import make_env

os.environ["WANDB_MODE"] = "disabled"
torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[1]
SMALL = ("obs.height=60", "obs.width=80")  # a quarter of the pixels: tests stay fast


def _lane_world(path: Path) -> bool:
    from omegaconf import OmegaConf

    from rewards.registry import world_of

    return world_of(OmegaConf.to_container(OmegaConf.load(path))) == "lane"


# the reward configs of the lane world (the goal arena's refuse it: tests/test_goal_navigation.py)
REWARDS = sorted(p.stem for p in (ROOT / "conf" / "reward").glob("*.yaml") if _lane_world(p))

spec = importlib.util.spec_from_file_location("collect_frames", ROOT / "scripts" / "collect_frames.py")
collect_frames = importlib.util.module_from_spec(spec)
spec.loader.exec_module(collect_frames)


def compose_cfg(name: str, *overrides: str):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return compose(name, overrides=list(overrides))


def collect_cfg(out_dir, *overrides: str):
    return compose_cfg("collect", f"collect.out_dir={out_dir}", "collect.progress=false",
                       "collect.maps=[loop,zigzag]", "collect.controller_fraction=0.3", *SMALL,
                       *overrides)


@pytest.fixture(scope="module")
def frames_dir(tmp_path_factory):
    """300 frames of 60 x 80 in shards of 50, every second shard validation."""
    root = tmp_path_factory.mktemp("frames")
    collect_frames.collect(collect_cfg(root, "collect.total_frames=300", "collect.shard_size=50",
                                       "collect.val_fraction=0.5"))
    return root


def save_model(path, shape=(60, 80, 3)) -> Path:
    torch.manual_seed(0)
    return checkpoint.save(path, checkpoint_payload(ConvAutoencoder(shape)))


# -- the model ---------------------------------------------------------------------------
def test_table2_shapes():
    model = ConvAutoencoder()
    assert model.code_shape == (32, 3, 5) and model.embedding_dim == 480
    x = torch.rand(2, 3, 120, 160)
    assert model(x).shape == x.shape
    assert model.embed(x).shape == (2, 480)
    # Odd sizes: the unpooling restores what floor pooling dropped (7 -> 15 and so on).
    other = ConvAutoencoder((97, 131, 3))
    assert other.code_shape == (32, 3, 4) and other.embedding_dim == 384
    assert other(torch.rand(1, 3, 97, 131)).shape == (1, 3, 97, 131)
    assert ConvAutoencoder((60, 80, 3)).embedding_dim == 32 * 1 * 2
    with pytest.raises(ValueError, match="too small"):
        ConvAutoencoder((16, 160, 3))


def test_encode_is_frozen_batched_and_matches_embed():
    model = ConvAutoencoder((60, 80, 3))
    frames = np.random.default_rng(0).integers(0, 256, (5, 60, 80, 3), dtype=np.uint8)
    codes = model.encode(frames, batch_size=2)
    assert codes.dtype == np.float32 and codes.shape == (5, 64)
    assert model.training  # the mode is restored
    np.testing.assert_allclose(codes, model.encode(frames, batch_size=256, channels_last=False),
                               rtol=1e-5, atol=1e-6)
    model.eval()
    x = torch.from_numpy(frames).permute(0, 3, 1, 2).float() / 255
    np.testing.assert_allclose(codes, model.embed(x).detach().numpy(), rtol=1e-5, atol=1e-6)
    assert model.encode(frames[0]).shape == (1, 64)
    as_tensor = model.encode(torch.from_numpy(frames))
    assert isinstance(as_tensor, torch.Tensor) and not as_tensor.requires_grad
    with pytest.raises(TypeError, match="uint8"):
        model.encode(frames.astype(np.float32))
    with pytest.raises(ValueError, match="60, 80, 3"):
        model.encode(frames[:, :30])


def test_grey_world_input_cancels_a_light_and_a_gain_and_is_saved(tmp_path):
    torch.manual_seed(0)
    model = ConvAutoencoder((60, 80, 3), input_norm="grey_world").eval()
    rng = np.random.default_rng(0)
    frames = rng.integers(20, 120, (3, 60, 80, 3)).astype(np.float64)
    # a darker, bluer light and a camera gain: each channel multiplied by one factor
    cast = np.clip(frames * np.array([0.55, 0.6, 0.8]) * 1.3, 0, 255)
    a, b = (model.encode(np.round(f).astype(np.uint8)) for f in (frames, cast))
    assert np.abs(a - b).max() < 0.02 * np.abs(a).max()  # rounding to uint8 only
    xs = [to_input(torch.from_numpy(np.round(f).astype(np.uint8))) for f in (frames, cast)]
    assert (model.target(xs[0]) - model.target(xs[1])).abs().mean() < 0.01
    plain = ConvAutoencoder((60, 80, 3))  # without it the encoder's input moves
    assert (plain.target(xs[0]) - plain.target(xs[1])).abs().mean() > 0.03
    x = torch.rand(2, 3, 60, 80)
    target = model.target(x)
    assert target.mean(dim=(2, 3)).sub(0.4).abs().max() < 0.05  # channel means at 0.4
    # saved, reloaded and used by the env wrapper's fused encoder alike
    path = checkpoint.save(tmp_path / "gw.pt", checkpoint_payload(model))
    loaded = load_autoencoder(path)
    assert loaded.input_norm == "grey_world"
    frames_u8 = np.round(frames).astype(np.uint8)
    fused = loaded.inference_encoder()(to_input(torch.from_numpy(frames_u8), channels_last=True))
    np.testing.assert_allclose(fused.numpy(), a, rtol=1e-4, atol=1e-5)
    with pytest.raises(ValueError, match="input_norm"):
        ConvAutoencoder((60, 80, 3), input_norm="gray")


def test_round_trip_on_a_tiny_set():
    """The decoder learns to rebuild 8 frames from their embeddings and unpooling indices."""
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    frames = np.zeros((8, 32, 48, 3), np.uint8)
    for k, f in enumerate(frames):  # road-like: sky, asphalt, one bright stripe each
        f[:10] = (110, 200, 250)
        f[10:] = 50
        col = int(rng.integers(4, 40))
        f[10:, col:col + 4] = 240
        f[10:, 2 * k:2 * k + 2] = (230, 200, 20)
    model = ConvAutoencoder((32, 48, 3))
    opt = torch.optim.Adam(model.parameters(), lr=1e-2)
    x = torch.from_numpy(frames).permute(0, 3, 1, 2).float() / 255
    first = None
    for _ in range(150):
        loss = torch.nn.functional.mse_loss(model(x), x)
        first = first if first is not None else float(loss.detach())
        opt.zero_grad()
        loss.backward()
        opt.step()
    model.eval()
    with torch.no_grad():
        final = float(torch.nn.functional.mse_loss(model(x), x))
    assert final < 0.1 * first and final < 0.01
    assert model.encode(frames).shape == (8, model.embedding_dim)


# -- frame shards ------------------------------------------------------------------------
def test_collected_shards(frames_dir):
    assert [split_of(k, 0.5) for k in range(6)] == ["train", "val"] * 3
    assert [split_of(k, 0.2) for k in range(10)].count("val") == 2
    shard = read_shard(frames_dir / "val" / "shard_00001.npz")
    assert shard["frames"].shape == (50, 60, 80, 3) and shard["frames"].dtype == np.uint8
    assert shard["pose"].shape == (50, 3) and shard["lane"].shape == (50, 3)
    assert set(shard["map"]) <= {"loop", "zigzag"} and set(shard["source"]) <= {"random", "controller"}
    assert shard["frames"].std() > 10  # real pictures, not blank frames
    train, val = FrameDataset(frames_dir, "train"), FrameDataset(frames_dir, "val")
    assert len(train) == len(val) == 150 and train[0].shape == (60, 80, 3)
    assert train.__getitems__([0, 3]).shape == (2, 60, 80, 3)


def test_collection_resumes_after_interruption(tmp_path, monkeypatch):
    settings = ("collect.total_frames=60", "collect.shard_size=20", "collect.val_fraction=0.5",
                "collect.teleport_every=5")
    reference = tmp_path / "reference"
    collect_frames.collect(collect_cfg(reference, *settings, "collect.maps=[loop]"))

    interrupted = tmp_path / "interrupted"
    real_savez, calls = np.savez_compressed, []

    def dies_mid_write(f, **arrays):
        calls.append(1)
        if len(calls) == 2:
            f.write(b"PK\x03\x04 half a shard")
            raise KeyboardInterrupt
        real_savez(f, **arrays)

    monkeypatch.setattr(np, "savez_compressed", dies_mid_write)
    with pytest.raises(KeyboardInterrupt):
        collect_frames.collect(collect_cfg(interrupted, *settings, "collect.maps=[loop]"))
    monkeypatch.setattr(np, "savez_compressed", real_savez)
    assert complete_shards(interrupted, 0.5) == 1
    assert list((interrupted / "val").iterdir()) == []  # no half-written shard
    (interrupted / "val" / ".shard_00001.abc.tmp").write_bytes(b"left by a killed run")

    with pytest.raises(ValueError, match="other settings"):
        collect_frames.collect(collect_cfg(interrupted, *settings, "collect.maps=[zigzag]"))
    summary = collect_frames.collect(collect_cfg(interrupted, *settings, "collect.maps=[loop]"))
    assert summary["shards"] == 3 and summary["val_shards"] == 1
    assert not list(interrupted.glob("*/.shard_*"))
    for k, split in enumerate(["train", "val", "train"]):
        a = read_shard(reference / split / f"shard_{k:05d}.npz")
        b = read_shard(interrupted / split / f"shard_{k:05d}.npz")
        assert a.keys() == b.keys()
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])



def test_a_randomised_collection_can_draw_an_appearance_per_segment(tmp_path, monkeypatch):
    from driving.envs.lane_following import LaneFollowingEnv

    resets, real_reset = [], LaneFollowingEnv.reset

    def counted(self, **kwargs):
        resets.append(1)
        return real_reset(self, **kwargs)

    monkeypatch.setattr(LaneFollowingEnv, "reset", counted)
    settings = ("collect.total_frames=40", "collect.shard_size=40", "collect.val_fraction=0.0",
                "collect.teleport_every=10", "collect.maps=[loop]",
                "collect.controller_fraction=1.0", "env.kwargs.randomize.enabled=true")
    collect_frames.collect(collect_cfg(tmp_path / "once", *settings))
    once = len(resets)
    resets.clear()
    collect_frames.collect(collect_cfg(tmp_path / "each", *settings,
                                       "collect.reset_every_segment=true"))
    assert len(resets) >= once + 3  # four segments: three more resets, three more draws
    a = read_shard(tmp_path / "once" / "train" / "shard_00000.npz")["frames"]
    b = read_shard(tmp_path / "each" / "train" / "shard_00000.npz")["frames"]
    np.testing.assert_array_equal(a[:10], b[:10])  # the first segment is drawn as before
    assert not np.array_equal(a[10:], b[10:])

# -- pretraining -------------------------------------------------------------------------
def test_two_epoch_pretraining_lowers_the_loss(frames_dir, tmp_path):
    cfg = compose_cfg("pretrain", f"pretrain.data_dir={frames_dir}", "pretrain.epochs=2",
                      "pretrain.batch_size=16", "pretrain.lr=2e-3", "pretrain.progress=false",
                      "pretrain.num_threads=1", "logger=none")
    result = pretrain(cfg, tmp_path)
    history = result["history"]
    assert [h["epoch"] for h in history] == [1, 2]
    assert history[1]["loss"] < history[0]["loss"]
    assert history[1]["val_loss"] < history[0]["val_loss"]
    assert result["best_val_loss"] == pytest.approx(history[1]["val_loss"])
    evals = [json.loads(line) for line in (tmp_path / "eval.jsonl").read_text().splitlines()]
    assert [row["step"] for row in evals] == [1, 2]
    assert sorted(p.name for p in (tmp_path / "recon").iterdir()) == ["epoch_001.png",
                                                                      "epoch_002.png"]
    state = torch.load(tmp_path / "checkpoints" / "best.pt", weights_only=True)
    assert state["input_shape"] == [60, 80, 3] and state["embedding_dim"] == 64
    assert state["epoch"] == 2 and state["config"]["pretrain"]["epochs"] == 2
    assert state["model"]["lane_head"] is False
    probe = json.loads((tmp_path / "probe.json").read_text())
    assert set(probe) == {"probe_r2_dist", "probe_r2_angle"}
    assert all(math.isfinite(v) and v <= 1 for v in probe.values())


def test_canonical_targets_are_the_same_pose_in_the_plain_look(tmp_path):
    from autoencoder.data import ShardError

    root = tmp_path / "frames"
    collect_frames.collect(collect_cfg(root, "collect.total_frames=40", "collect.shard_size=20",
                                       "collect.val_fraction=0.5", "collect.canonical=true",
                                       "collect.reset_every_segment=true",
                                       "env.kwargs.randomize.enabled=true"))
    train = FrameDataset(root, "train", canonical=True)
    assert train.canonical.shape == train.frames.shape and train.canonical.dtype == torch.uint8
    assert (train.canonical.float() - train.frames.float()).abs().mean() > 3  # another look
    # each canonical frame is the plain env's camera at the frame's pose
    base = compose_cfg("collect", "collect.out_dir=unused", *SMALL)
    from omegaconf import OmegaConf
    env = make_env(OmegaConf.merge(base.env, {"kwargs": {"map": str(train.meta["map"][3]),
                                                         "movers": {"enabled": False}}}),
                   None, base.obs)
    env.reset(seed=0)
    again = env.unwrapped.teleport(*train.meta["pose"][3].astype(float))
    env.close()
    diff = np.abs(again.astype(int) - train.canonical[3].numpy().astype(int))
    assert diff.mean() < 0.5, diff.mean()  # the pose is stored in float32: a few edge pixels move
    cfg = compose_cfg("pretrain", f"pretrain.data_dir={root}", "pretrain.epochs=1",
                      "pretrain.batch_size=8", "pretrain.progress=false", "pretrain.probe_frames=0",
                      "pretrain.num_threads=1", "logger=none", "pretrain.target=canonical")
    assert math.isfinite(pretrain(cfg, tmp_path / "ae")["best_val_loss"])
    plain = tmp_path / "plain"
    collect_frames.collect(collect_cfg(plain, "collect.total_frames=20", "collect.shard_size=10",
                                       "collect.val_fraction=0.5"))
    with pytest.raises(ShardError, match="collect.canonical=true"):
        FrameDataset(plain, "train", canonical=True)
    with pytest.raises(ValueError, match="pretrain.target"):
        pretrain(compose_cfg("pretrain", f"pretrain.data_dir={plain}", "logger=none",
                             "pretrain.target=plain"), tmp_path / "bad")


class _PoseFrames:
    """A stand-in split whose "frames" are the lane poses themselves (dist, -, angle)."""

    def __init__(self, lane: np.ndarray):
        self.meta, self.frames = {"lane": lane}, torch.from_numpy(lane)

    def __len__(self) -> int:
        return len(self.frames)


@pytest.mark.parametrize("informative", [True, False])
def test_the_lane_probe_reads_pose_only_where_the_embedding_holds_it(informative):
    from autoencoder.pretrain import lane_probe

    rng = np.random.default_rng(0)
    mix = rng.standard_normal((3, 16))

    class Encoder:  # an embedding that mixes the pose linearly, or noise that ignores it
        @staticmethod
        def encode(frames: np.ndarray) -> np.ndarray:
            noise = rng.standard_normal((len(frames), 16))
            return frames @ mix + 0.01 * noise if informative else noise

    splits = [_PoseFrames(rng.uniform(-0.2, 0.2, (300, 3))) for _ in range(2)]
    probe = lane_probe(Encoder(), *splits, frames=300, seed=0)
    if informative:
        assert probe["probe_r2_dist"] > 0.99 and probe["probe_r2_angle"] > 0.99
    else:
        assert probe["probe_r2_dist"] < 0.2 and probe["probe_r2_angle"] < 0.2


def test_lane_targets_mask_frames_off_the_lane():
    from autoencoder.model import lane_targets

    targets, mask = lane_targets(np.array([[0.05, 1.0, 0.0], [np.nan, np.nan, np.nan],
                                           [-0.02, 0.9, np.pi / 2]], np.float32))
    assert mask.tolist() == [True, False, True]
    np.testing.assert_allclose(targets[0].numpy(), [0.5, 0.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(targets[2].numpy(), [-0.2, 1.0, 0.0], atol=1e-6)


def test_a_lane_head_is_trained_with_the_reconstruction_and_kept_in_the_checkpoint(frames_dir, tmp_path):
    from autoencoder.model import load_autoencoder

    runs = {}
    for weight in (0.0, 1.0):
        cfg = compose_cfg("pretrain", f"pretrain.data_dir={frames_dir}", "pretrain.epochs=6",
                          "pretrain.batch_size=16", "pretrain.lr=2e-3", "pretrain.progress=false",
                          "pretrain.num_threads=1", "logger=none", f"pretrain.lane_head_weight={weight}",
                          "pretrain.probe_frames=150")
        runs[weight] = pretrain(cfg, tmp_path / str(weight))
    model = load_autoencoder(tmp_path / "1.0" / "checkpoints" / "best.pt")
    assert model.lane_head is not None and model.lane_head.out_features == 3
    assert load_autoencoder(tmp_path / "0.0" / "checkpoints" / "best.pt").lane_head is None
    shard = read_shard(frames_dir / "train" / "shard_00000.npz")
    assert model.encode(shard["frames"][:4]).shape == (4, 64)  # agents read the embedding only
    # The head learned: its lane error on training frames is below a fresh head's.
    from autoencoder.model import ConvAutoencoder, lane_targets, to_input
    from autoencoder.pretrain import lane_loss

    torch.manual_seed(0)
    fresh = ConvAutoencoder((60, 80, 3), lane_head=True).eval()
    x = to_input(torch.from_numpy(shard["frames"]))
    lane = lane_targets(shard["lane"])
    with torch.no_grad():
        assert lane_loss(model.reconstruct(x)[1], *lane) < lane_loss(fresh.reconstruct(x)[1], *lane)
    assert all(math.isfinite(r["probe_r2_dist"]) for r in runs.values())


# -- EncodeObservation and training on embeddings -----------------------------------------
def encoded_env_cfg(ckpt, *overrides: str):
    return compose_cfg("train", "env.kwargs.map=loop", "obs=encoded", f"obs.checkpoint={ckpt}",
                       *SMALL, *overrides)


@pytest.mark.parametrize("reward", REWARDS)
def test_encoded_env_with_every_reward(tmp_path, reward):
    ckpt = save_model(tmp_path / "ae.pt")
    cfg = encoded_env_cfg(ckpt, f"reward={reward}")
    env = make_env(cfg.env, cfg.reward, cfg.obs)
    try:
        assert env.observation_space.shape == (64,) and env.observation_space.dtype == np.float32
        obs, _ = env.reset(seed=0)
        assert obs.shape == (64,) and obs.dtype == np.float32
        for _ in range(3):
            obs, reward_value, *_ = env.step(env.action_space.sample())
        assert obs.shape == (64,) and np.isfinite(obs).all() and np.isfinite(reward_value)
    finally:
        env.close()


def test_the_fused_encoder_gives_the_frozen_embedding(tmp_path):
    """EncodeObservation folds BatchNorm into the convs: the same embedding as encode()."""
    from driving.envs.wrappers import EncodeObservation

    torch.manual_seed(0)
    model = ConvAutoencoder((60, 80, 3))
    for module in model.modules():  # statistics far from the (0, 1) that folding would hide
        if isinstance(module, torch.nn.BatchNorm2d):
            module.running_mean.uniform_(-0.5, 0.5)
            module.running_var.uniform_(0.2, 3.0)
            module.weight.data.uniform_(0.5, 1.5)
            module.bias.data.uniform_(-0.2, 0.2)
    ckpt = checkpoint.save(tmp_path / "ae.pt", checkpoint_payload(model))
    cfg = encoded_env_cfg(ckpt, "obs.kind=pixels")
    env = EncodeObservation(make_env(cfg.env, None, cfg.obs), ckpt)
    try:
        frame = env.env.reset(seed=0)[0]
        np.testing.assert_allclose(env.observation(frame), env.model.encode(frame)[0],
                                   rtol=1e-4, atol=1e-5)
        assert float(np.abs(env.observation(frame)).max()) > 0.1
    finally:
        env.close()


def test_encoded_checkpoint_errors(tmp_path):
    from driving.envs.wrappers import EncodeObservation

    big = save_model(tmp_path / "big.pt", (120, 160, 3))
    cfg = encoded_env_cfg(big)
    with pytest.raises(CheckpointMismatch, match=r"big\.pt.*120 x 160 x 3.*60 x 80 x 3"):
        make_env(cfg.env, None, cfg.obs)
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match=r"corrupt\.pt"):
        make_env(encoded_env_cfg(corrupt).env, None, encoded_env_cfg(corrupt).obs)
    missing = tmp_path / "missing.pt"
    with pytest.raises(CheckpointError, match=r"missing\.pt does not exist"):
        make_env(encoded_env_cfg(missing).env, None, encoded_env_cfg(missing).obs)
    not_ae = checkpoint.save(tmp_path / "agent.pt", {"step": 1})
    with pytest.raises(CheckpointMismatch, match=r"agent\.pt: missing"):
        make_env(encoded_env_cfg(not_ae).env, None, encoded_env_cfg(not_ae).obs)
    from autoencoder.model import load_autoencoder

    good = checkpoint.load(save_model(tmp_path / "good.pt"))
    for name, broken in (("empty_model", {**good, "model": {}}),
                         ("text_shape", {**good, "input_shape": "abc"})):
        path = checkpoint.save(tmp_path / f"{name}.pt", broken)
        with pytest.raises(CheckpointMismatch, match=rf"{name}\.pt: its input_shape or model"):
            load_autoencoder(path)
    small = save_model(tmp_path / "small.pt")
    env = make_env(encoded_env_cfg(small, "obs.kind=pixels").env, None,
                   encoded_env_cfg(small, "obs.kind=pixels").obs)
    try:
        with pytest.raises(ValueError, match=r"small\.pt.*64 floats, but 480"):
            EncodeObservation(env, small, embedding_dim=480)
    finally:
        env.close()


TINY_TRAIN = ("train.total_steps=60", "train.start_steps=30", "eval.every=60", "eval.episodes=1",
              "eval.video=false", "env.max_episode_steps=30", "replay.capacity=100",
              "algo.batch_size=16", "train.num_threads=1", "train.progress=false", "logger=none")


def test_tiny_encoded_training_ddpg(tmp_path):
    from driving.training.workspace import Workspace

    ckpt = save_model(tmp_path / "ae.pt")
    ws = Workspace(encoded_env_cfg(ckpt, "algo=ddpg", *TINY_TRAIN), run_dir=tmp_path / "run")
    assert ws.config["algo"]["obs_kind"] == "vector" and ws.config["algo"]["obs_shape"] == [64]
    widths = [m.out_features for m in ws.agent.actor.modules() if isinstance(m, torch.nn.Linear)]
    assert widths[:2] == [400, 300]
    assert not any(isinstance(m, torch.nn.Conv2d) for m in ws.agent.actor.modules())
    assert np.isfinite(ws.train())
    assert len(ws.replay) == 60


def test_tiny_encoded_training_td3_from_the_command_line(tmp_path):
    ckpt = save_model(tmp_path / "ae.pt")
    run_dir = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "scripts" / "train.py"), "algo=td3", "env.kwargs.map=loop",
           "obs=encoded", f"obs.checkpoint={ckpt}", *SMALL, *TINY_TRAIN, f"hydra.run.dir={run_dir}"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "WANDB_MODE": "disabled"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    state = torch.load(run_dir / "checkpoints" / "latest.pt", weights_only=True)
    assert state["step"] == 60 and state["config"]["algo"]["obs_shape"] == [64]
    assert state["config"]["algo"]["_target_"].endswith("TD3Agent")


def test_an_encoded_run_folder_is_self_contained_and_movable(tmp_path):
    import shutil

    from driving.training.factory import load_policy, make_env_from_run
    from driving.training.workspace import Workspace

    ckpt = save_model(tmp_path / "ae.pt")
    Workspace(encoded_env_cfg(ckpt, "algo=td3", *TINY_TRAIN), run_dir=tmp_path / "run").train()
    assert (tmp_path / "run" / "autoencoder.pt").read_bytes() == Path(ckpt).read_bytes()
    moved = tmp_path / "elsewhere"
    shutil.move(tmp_path / "run", moved)
    Path(ckpt).unlink()  # the original encoder is gone: the run uses its own copy
    env = make_env_from_run(moved)
    policy = load_policy(moved)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (64,) and env.action_space.contains(policy.act(obs))
    env.close()


def test_another_encoder_is_refused_by_a_resume_and_by_a_run_that_lost_its_copy(tmp_path):
    """A resume with a re-pretrained encoder is refused before it touches the run's copy; a
    new run in the folder moves the old one aside with its copy; and a run whose own copy is
    gone does not silently encode with a replaced file."""
    from driving.checkpoint import CheckpointError
    from driving.training.factory import make_env_from_run
    from driving.training.workspace import Workspace

    ckpt = save_model(tmp_path / "ae.pt")
    run = tmp_path / "run"
    Workspace(encoded_env_cfg(ckpt, "algo=td3", *TINY_TRAIN), run_dir=run).train()
    original = (run / "autoencoder.pt").read_bytes()
    torch.manual_seed(1)  # re-pretrained into the same file: other weights
    checkpoint.save(ckpt, checkpoint_payload(ConvAutoencoder((60, 80, 3))))
    assert Path(ckpt).read_bytes() != original
    with pytest.raises(CheckpointError, match=r"obs\.sha256"):
        Workspace(encoded_env_cfg(ckpt, "algo=td3", *TINY_TRAIN, "train.resume=true"),
                  run_dir=run)
    assert (run / "autoencoder.pt").read_bytes() == original
    ws = Workspace(encoded_env_cfg(ckpt, "algo=td3", *TINY_TRAIN), run_dir=run)
    (previous,) = (run / "previous").iterdir()
    assert (previous / "autoencoder.pt").read_bytes() == original
    assert (run / "autoencoder.pt").read_bytes() == Path(ckpt).read_bytes()
    ws.close()
    (previous / "autoencoder.pt").unlink()  # the old run's own copy is gone: obs.checkpoint
    with pytest.raises(ValueError, match="is not the one it trained on"):
        make_env_from_run(previous)


def test_two_pretrainings_into_one_folder_the_second_is_refused(frames_dir, tmp_path):
    from driving.files import FolderLock, FolderLockedError

    held = FolderLock(tmp_path / "ae", "run.lock").acquire()  # another writer holds it
    try:
        cfg = compose_cfg("pretrain", f"pretrain.data_dir={frames_dir}", "pretrain.epochs=1",
                          "pretrain.progress=false", "logger=none", "pretrain.probe_frames=0")
        with pytest.raises(FolderLockedError, match=str(os.getpid())):
            pretrain(cfg, tmp_path / "ae")
        assert not (tmp_path / "ae" / "checkpoints").exists()  # nothing written
    finally:
        held.release()
