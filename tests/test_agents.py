import numpy as np
import pytest
import torch
from torch import nn

from driving import checkpoint
from driving.agents import DDPGAgent, TD3Agent
from driving.agents.networks import EnsembleLinear, PaperCNN, build_networks, obs_kind
from driving.training.replay import Batch

torch.set_num_threads(1)

SMALL_IMAGE = (60, 80, 3)


def linear_widths(module: nn.Module) -> list[tuple[int, ...]]:
    """(in, out) of each nn.Linear; (members, in, out) of each EnsembleLinear."""
    return [(m.in_features, m.out_features) if isinstance(m, nn.Linear) else tuple(m.weight.shape)
            for m in module.modules() if isinstance(m, nn.Linear | EnsembleLinear)]


def random_batch(obs_shape, size=8, terminated=None, seed=0) -> Batch:
    rng = np.random.default_rng(seed)
    if len(obs_shape) == 3:
        obs = rng.integers(0, 256, (size, *obs_shape), dtype=np.uint8)
        next_obs = rng.integers(0, 256, (size, *obs_shape), dtype=np.uint8)
    else:
        obs = rng.standard_normal((size, *obs_shape)).astype(np.float32)
        next_obs = rng.standard_normal((size, *obs_shape)).astype(np.float32)
    if terminated is None:
        terminated = np.zeros(size, np.float32)
    return Batch(obs, rng.uniform(-1, 1, (size, 2)).astype(np.float32),
                 rng.standard_normal(size).astype(np.float32), next_obs, terminated)


def test_paper_cnn_flattens_120x160_to_4032_and_takes_any_size():
    assert PaperCNN((120, 160, 3)).out_dim == 4032
    cnn = PaperCNN(SMALL_IMAGE)
    out = cnn(torch.randint(0, 256, (2, *SMALL_IMAGE), dtype=torch.uint8))
    assert out.shape == (2, cnn.out_dim)
    # The dummy pass leaves the BatchNorm statistics alone.
    bn = next(m for m in PaperCNN((120, 160, 3)).modules() if isinstance(m, nn.BatchNorm2d))
    assert int(bn.num_batches_tracked) == 0 and torch.all(bn.running_mean == 0)
    with pytest.raises(ValueError, match="too small"):
        PaperCNN((32, 32, 3))


def test_heads_match_the_paper():
    _, actor, critic = build_networks("pixels", (120, 160, 3), 2, num_q=1)
    assert linear_widths(actor) == [(4032, 512), (512, 2)]
    assert linear_widths(critic) == [(1, 4032, 256), (1, 258, 128), (1, 128, 1)]
    _, _, modified = build_networks("pixels", (120, 160, 3), 2, num_q=1, modified_critic=True,
                                    action_hidden=64)
    assert linear_widths(modified) == [(1, 4032, 256), (1, 2, 64), (1, 320, 128), (1, 128, 1)]
    _, actor, critic = build_networks("vector", (480,), 2, num_q=2)
    assert linear_widths(actor) == [(480, 400), (400, 300), (300, 2)]
    assert linear_widths(critic) == [(2, 482, 400), (2, 400, 300), (2, 300, 1)]
    assert obs_kind((120, 160, 3), np.uint8) == "pixels"
    assert obs_kind((480,), np.float32) == "vector"
    with pytest.raises(ValueError):
        obs_kind((4, 4), np.float32)


def test_separate_encoders_are_separate_and_shared_is_one():
    encoder, actor, critic = build_networks("pixels", SMALL_IMAGE, 2, num_q=2)
    cnns = [actor.encoder, *critic.encoders]
    assert len({id(m) for m in cnns}) == 3 and all(isinstance(m, PaperCNN) for m in cnns)
    assert not list(encoder.parameters())
    encoder, actor, critic = build_networks("pixels", SMALL_IMAGE, 2, num_q=2,
                                            shared_encoder=True)
    assert isinstance(encoder, PaperCNN)
    assert sum(isinstance(m, PaperCNN) for m in (*actor.modules(), *critic.modules())) == 0


@pytest.mark.parametrize("cls", [DDPGAgent, TD3Agent])
def test_act_respects_the_action_bounds(cls):
    agent = cls((3,), "vector", [0.0, -2.0], [1.0, 2.0], exploration_noise=5.0)
    obs = np.random.default_rng(0).standard_normal((64, 3)).astype(np.float32)
    for explore in (False, True):
        actions = agent.act(obs, explore=explore)
        assert actions.shape == (64, 2) and actions.dtype == np.float32
        assert np.all(actions >= [0, -2]) and np.all(actions <= [1, 2])
    assert agent.act(obs[0], explore=True).shape == (2,)
    np.testing.assert_array_equal(agent.act(obs, explore=False), agent.act(obs, explore=False))


def test_target_bootstraps_through_truncation_not_termination():
    agent = DDPGAgent((3,), "vector", [-1.0, -1.0], [1.0, 1.0], discount=0.9)
    with torch.no_grad():  # Q'(s', a') = 5 everywhere
        for p in agent.critic_target.parameters():
            p.zero_()
        agent.critic_target.joint.layers[-1].bias.fill_(5.0)
    reward = torch.tensor([[1.0], [1.0]])
    next_obs = torch.randn(2, 3)
    # A truncated transition is stored with terminated = 0: it bootstraps.
    terminated = torch.tensor([[1.0], [0.0]])
    target = agent.target_q(reward, next_obs, terminated)
    torch.testing.assert_close(target, torch.tensor([[1.0], [1.0 + 0.9 * 5.0]]))


def test_td3_target_takes_the_smaller_critic():
    agent = TD3Agent((3,), "vector", [-1.0, -1.0], [1.0, 1.0], discount=0.5)
    with torch.no_grad():
        for p in agent.critic_target.parameters():
            p.zero_()
        agent.critic_target.joint.layers[-1].bias[0].fill_(4.0)
        agent.critic_target.joint.layers[-1].bias[1].fill_(-2.0)
    target = agent.target_q(torch.zeros(1, 1), torch.randn(1, 3), torch.zeros(1, 1))
    torch.testing.assert_close(target, torch.tensor([[-1.0]]))


def params(module: nn.Module) -> list[torch.Tensor]:
    return [p.detach().clone() for p in module.parameters()]


def same(a: list[torch.Tensor], b: list[torch.Tensor]) -> bool:
    return all(torch.equal(x, y) for x, y in zip(a, b, strict=True))


def test_td3_delays_the_actor_and_the_targets():
    agent = TD3Agent((3,), "vector", [-1.0, -1.0], [1.0, 1.0])
    batch = random_batch((3,))
    actor, actor_target, critic_target = (params(agent.actor), params(agent.actor_target),
                                          params(agent.critic_target))
    critic = params(agent.critic)
    first = agent.update(batch)
    assert "actor_loss" not in first and {"critic_loss", "q"} <= set(first)
    assert not same(critic, params(agent.critic))
    assert same(actor, params(agent.actor))
    assert same(actor_target, params(agent.actor_target))
    assert same(critic_target, params(agent.critic_target))
    second = agent.update(batch)
    assert "actor_loss" in second
    assert not same(actor, params(agent.actor))
    assert not same(actor_target, params(agent.actor_target))
    assert not same(critic_target, params(agent.critic_target))
    assert agent.num_updates == 2
    assert all(isinstance(v, float) for v in second.values())


def test_ddpg_updates_actor_every_step():
    agent = DDPGAgent((3,), "vector", [-1.0, -1.0], [1.0, 1.0])
    assert "actor_loss" in agent.update(random_batch((3,)))


def test_shared_encoder_is_trained_by_the_critic_only():
    # With the critic frozen (lr 0) an update moves the actor but not the shared CNN.
    agent = TD3Agent(SMALL_IMAGE, "pixels", [0.0, 0.0], [1.0, 1.0], shared_encoder=True,
                     policy_delay=1, critic_lr=0.0)
    conv = [p for n, p in agent.encoder.named_parameters() if "running" not in n]
    before, actor = [p.detach().clone() for p in conv], params(agent.actor)
    agent.update(random_batch(SMALL_IMAGE))
    assert same(before, [p.detach() for p in conv])
    assert not same(actor, params(agent.actor))
    actor_ids = {id(p) for p in agent.actor_opt.param_groups[0]["params"]}
    assert not actor_ids & {id(p) for p in agent.encoder.parameters()}
    # ... and the critic does train it: every encoder weight is in its optimiser, and an update
    # with the actor frozen moves the convolutions.
    critic_ids = {id(p) for g in agent.critic_opt.param_groups for p in g["params"]}
    assert {id(p) for p in agent.encoder.parameters()} <= critic_ids
    agent = TD3Agent(SMALL_IMAGE, "pixels", [0.0, 0.0], [1.0, 1.0], shared_encoder=True,
                     policy_delay=1, actor_lr=0.0)
    conv = [p for n, p in agent.encoder.named_parameters() if "running" not in n]
    before = [p.detach().clone() for p in conv]
    agent.update(random_batch(SMALL_IMAGE))
    assert not same(before, [p.detach() for p in conv])


@pytest.mark.parametrize("shared", [False, True])
def test_pixel_update_bf16_channels_last(shared):
    agent = TD3Agent(SMALL_IMAGE, "pixels", [0.0, -1.0], [1.0, 1.0], shared_encoder=shared,
                     bf16=True, channels_last=True, dropout=0.5, modified_critic=True)
    batch = random_batch(SMALL_IMAGE, terminated=np.array([0, 1] * 4, np.float32))
    for _ in range(2):
        metrics = agent.update(batch)
    assert all(np.isfinite(v) for v in metrics.values())
    action = agent.act(batch.obs[0], explore=False)
    assert action.shape == (2,) and 0 <= action[0] <= 1


def test_state_dict_round_trip(tmp_path):
    kwargs = dict(obs_shape=SMALL_IMAGE, obs_kind="pixels", action_low=[0.0, -1.0],
                  action_high=[1.0, 1.0])
    agent = TD3Agent(**kwargs)
    for _ in range(2):
        agent.update(random_batch(SMALL_IMAGE))
    path = checkpoint.save(tmp_path / "agent.pt", {"agent": agent.state_dict()})
    other = TD3Agent(**kwargs)
    other.load_state_dict(checkpoint.load(path)["agent"])
    assert other.num_updates == 2
    obs = random_batch(SMALL_IMAGE).obs
    np.testing.assert_array_equal(agent.act(obs, explore=False), other.act(obs, explore=False))
    # Both go on identically (same optimiser states, same targets, same noise).
    batch = random_batch(SMALL_IMAGE, seed=1)
    torch.manual_seed(0)
    a = agent.update(batch)
    torch.manual_seed(0)
    b = other.update(batch)
    assert a == pytest.approx(b)


def test_ensemble_critic_equals_separate_q_functions():
    _, _, critic = build_networks("vector", (5,), 2, num_q=2)
    obs, action = torch.randn(7, 5), torch.rand(7, 2)
    qs = critic(obs, action)
    assert qs.shape == (2, 7, 1)
    torch.testing.assert_close(critic.q1(obs, action), qs[0])
    for k in range(2):  # member k is an ordinary MLP on concat(s, a)
        x = torch.cat([obs, action], -1)
        for index, layer in enumerate(critic.joint.layers):
            x = x @ layer.weight[k] + layer.bias[k]
            x = torch.relu(x) if index < len(critic.joint.layers) - 1 else x
        torch.testing.assert_close(qs[k], x)


def test_benchmark_measure_reports_rate_and_load():
    from driving.analysis.bench_agent import measure

    row = measure((8,), "vector", 4, warmup=1, min_updates=2, min_seconds=0.0, windows=2,
                  bf16=True)
    assert row["updates"] == 4 and row["updates_per_s"] > 0 and row["bf16"] is True
    assert "loadavg_before" in row and "loadavg_after" in row


def test_denormal_adam_benchmark_restores_the_flush_mode():
    from driving.analysis.bench_agent import flushes_denormals, measure_denormal_adam

    for mode in (False, True):
        torch.set_flush_denormal(mode)
        row = measure_denormal_adam(steps=2)
        assert row["plain"]["ms_per_step"] > 0 and row["flush"]["ms_per_step"] > 0
        assert row["plain_over_flush"] > 0 and "loadavg_before" in row["flush"]
        assert flushes_denormals() is mode  # the mode is back as it was


def test_random_shift_benchmark_times_both_ways():
    from driving.analysis.bench_agent import measure_random_shift

    row = measure_random_shift(batch_size=4, repeats=2)
    assert row["gather"]["ms"] > 0 and row["crop"]["ms"] > 0 and row["gather_over_crop"] > 0
    assert "loadavg_before" in row["crop"]


def test_frame_stack_sampling_benchmark_times_both_ways():
    from driving.analysis.bench_agent import measure_stack_sampling

    row = measure_stack_sampling(batch_size=4, capacity=20, repeats=2)
    assert row["whole"]["ms"] > 0 and row["rebuilt"]["ms"] > 0 and row["rebuilt_over_whole_ms"] > 0
    assert row["whole_over_rebuilt_memory"] == 3.0  # one frame per slot instead of three


def test_vector_hidden_widths_are_config():
    from driving.agents.td3 import TD3Agent

    agent = TD3Agent([24], "vector", [-1.0, -1.0], [1.0, 1.0], vector_hidden=[800, 600])
    widths = [m.out_features for m in agent.actor.head if hasattr(m, "out_features")]
    assert widths == [800, 600, 2]


def test_random_shift_moves_each_image_by_its_own_offset_and_replicates_edges():
    from driving.agents.ddpg import random_shift

    h, w = 6, 8
    grid = torch.arange(h * w, dtype=torch.uint8).view(1, h, w, 1).repeat(64, 1, 1, 3)
    out = random_shift(grid, 2, torch.Generator().manual_seed(0))
    assert out.shape == grid.shape and out.dtype == torch.uint8
    offsets = set()
    for img in out[..., 0]:
        # The centre pixel of a shifted image is the original at (row + dy, col + dx).
        value = int(img[3, 4])
        dy, dx = value // w - 3, value % w - 4
        assert -2 <= dy <= 2 and -2 <= dx <= 2
        rows = (torch.arange(h) + dy).clamp(0, h - 1)
        cols = (torch.arange(w) + dx).clamp(0, w - 1)
        assert torch.equal(img, grid[0, ..., 0][rows][:, cols])  # edges replicated
        offsets.add((dy, dx))
    assert len(offsets) > 10  # per-image offsets, not one for the batch
    assert torch.equal(random_shift(grid, 0), grid)


@pytest.mark.parametrize("pad", [0, 1, 4])
def test_random_shift_crops_and_gathers_the_same_pixels_from_the_same_draws(pad):
    from driving.agents.ddpg import random_shift

    images = torch.randint(0, 256, (16, 20, 30, 3), dtype=torch.uint8)
    crop = random_shift(images, pad, torch.Generator().manual_seed(5), gather=False)
    gathered = random_shift(images, pad, torch.Generator().manual_seed(5), gather=True)
    assert torch.equal(crop, gathered) and crop.is_contiguous()
    assert torch.equal(random_shift(images, pad, torch.Generator().manual_seed(5)), crop)  # CPU: crop


def test_augmented_pixel_update_runs_and_vectors_refuse_it():
    agent = TD3Agent(SMALL_IMAGE, "pixels", [0.0, -1.0], [1.0, 1.0], shared_encoder=True,
                     augment_shift=4)
    batch = random_batch(SMALL_IMAGE)
    assert all(np.isfinite(v) for v in agent.update(batch).values())
    with pytest.raises(ValueError, match="random shifts are for image observations"):
        TD3Agent((10,), "vector", [-1.0, -1.0], [1.0, 1.0], augment_shift=4)


def test_a_loaded_agent_draws_the_shifts_it_would_have_drawn():
    """The DrQ shift generator is part of the agent's state: a resume does not replay the
    run's first shifts."""
    agent = TD3Agent(SMALL_IMAGE, "pixels", [0.0, -1.0], [1.0, 1.0], augment_shift=4)
    agent.update(random_batch(SMALL_IMAGE))
    state = agent.state_dict()
    expected = torch.randint(0, 1000, (8,), generator=agent._augment_gen)
    loaded = TD3Agent(SMALL_IMAGE, "pixels", [0.0, -1.0], [1.0, 1.0], augment_shift=4)
    loaded.load_state_dict(state)
    assert torch.equal(torch.randint(0, 1000, (8,), generator=loaded._augment_gen), expected)


@pytest.mark.parametrize("penalty", [0.0, 0.5])
def test_preact_penalty_pulls_a_saturated_actor_off_the_tanh_corner(penalty):
    # An actor pushed into the tanh's flat corner (last bias 6: tanh 0.99999) hardly moves
    # under the critic's gradient alone; the pre-tanh penalty brings it back.
    agent = DDPGAgent((3,), "vector", [-1.0, -1.0], [1.0, 1.0], actor_lr=1e-2,
                      critic_lr=0.0, preact_penalty=penalty)
    with torch.no_grad():
        agent.actor.head[-1].bias.fill_(6.0)
    batch = random_batch((3,), size=32)
    first = agent.update(batch)
    assert first["actor_saturated"] == 1.0
    for _ in range(200):
        last = agent.update(batch)
    preact = agent.actor.preact(torch.as_tensor(batch.obs)).abs().mean().item()
    if penalty:
        assert last["actor_saturated"] < 0.1 and preact < 3.0
    else:
        assert last["actor_saturated"] == 1.0 and preact > 5.0


def test_bf16_auto_follows_the_hardware(monkeypatch):
    from driving.agents import device as dev
    real = dev.native_bf16
    for native in (False, True):
        monkeypatch.setattr(dev, "native_bf16", lambda _device, native=native: native)
        assert dev.use_bf16("auto", "cpu") is native
        assert DDPGAgent((3,), "vector", [-1.0], [1.0], bf16="auto").bf16 is native
    assert dev.use_bf16(True, "cpu") is True and dev.use_bf16(False, "cpu") is False
    with pytest.raises(ValueError, match="algo.bf16 must be true, false or auto"):
        DDPGAgent((3,), "vector", [-1.0], [1.0], bf16="yes")
    # The real probe answers a bool on this machine whatever it has.
    assert isinstance(real("cpu"), bool) and real("meta") is False


@pytest.mark.parametrize("key, value", [("preact_penalty", -1.0), ("bf16", "sometimes")])
def test_config_rejects_a_bad_algo_value_naming_it(key, value):
    from omegaconf import OmegaConf

    from driving.training.schema import validate
    cfg = OmegaConf.create({"algo": {key: value, "discount": 0.99, "tau": 0.005}, "train": {}})
    with pytest.raises(ValueError, match=f"algo.{key}"):
        validate(cfg)


@pytest.mark.parametrize("kind,shape", [("pixels", SMALL_IMAGE), ("vector", (480,))])
@pytest.mark.parametrize("shared", [False, True])
def test_layer_norm_bounds_the_features_of_either_input(kind, shape, shared):
    # algo.layer_norm puts LayerNorm + tanh between the encoder and the heads; for pixels
    # it sits on the CNN's flat output (it was once ignored there).
    agent = TD3Agent(shape, kind, [0.0, -1.0], [1.0, 1.0], shared_encoder=shared,
                     layer_norm=True, bf16=kind == "pixels", channels_last=kind == "pixels")
    modules = [*agent.encoder.modules(), *agent.actor.modules(), *agent.critic.modules()]
    encoder = agent.encoder if shared else agent.actor.encoder
    norms = [m for m in modules if isinstance(m, nn.LayerNorm)]
    assert norms and all(m.normalized_shape == (encoder.out_dim,) for m in norms)
    batch = random_batch(shape)
    with torch.no_grad():
        features = encoder(torch.as_tensor(batch.obs))
    assert features.abs().max() <= 1.0
    # Per sample, LayerNorm gives zero-mean features before the tanh.
    assert features.mean(dim=1).abs().max() < 0.2
    assert all(np.isfinite(v) for v in agent.update(batch).values())
    plain = TD3Agent(shape, kind, [0.0, -1.0], [1.0, 1.0], shared_encoder=shared)
    assert not any(isinstance(m, nn.LayerNorm) for m in
                   (*plain.encoder.modules(), *plain.actor.modules(), *plain.critic.modules()))
